"""Stage 2's report rows (cpg.sections.stage2_phase) on constructed sweeps whose answers are
known: targets met, targets at the best whole-step phase, the thesis-grid tallies and the wall time."""

import pandas as pd
import pytest

from cpg.sections import stage2_phase as s2

H = 0.002
THRESHOLD = 1.0


def sweep(rows):
    return pd.DataFrame(rows, columns=["frequency_hz", "phase_deg", "fitness_deg2", "generations"])


def test_reachable_phases_have_a_zero_best_possible_and_halfway_ones_do_not():
    # at f Hz a whole step moves the phase by 360 f h degrees: 0.72 deg at 1 Hz, 2.52 deg at 3.5 Hz
    limits = s2.best_possible(sweep([(1.0, 90.0, 0, 1), (3.5, 1.26, 0, 1)]), H)
    assert limits[0] == pytest.approx(0.0, abs=1e-9)
    assert limits[1] > THRESHOLD  # 1.26 deg from both neighbours


def test_sweep_row_counts_met_targets_and_tallies_the_thesis_grid():
    grid = s2.GridTally()
    df = sweep([(1.0, 90.0, 0.1, 1), (1.0, 45.36, 5.0, 3)])
    row = s2.sweep_row("phases_at_1hz", df, {"thesis_grid": True, "i23_scale": 1}, THRESHOLD, H, grid)
    assert row["ours"] == "1/2" and row["match"] == "no" and row["thesis"] == "all"
    assert row["note"] == "max 3, mean 2.00 generations; I23 x 1"
    assert grid.generations == [1, 3] and grid.infeasible == []


def test_a_target_at_its_best_possible_phase_counts_as_reached():
    grid = s2.GridTally()
    base = sweep([(3.5, 1.26, 0.0, 10)])
    limit = float(s2.best_possible(base, H)[0])
    df = base.assign(fitness_deg2=[limit])
    row = s2.sweep_row("custom", df, {"thesis_grid": True, "i23_scale": 1000}, THRESHOLD, H, grid)
    assert row["ours"] == "0/1 (+1 at the best possible)" and row["match"] == "yes"
    assert grid.generations == [] and grid.infeasible == ["custom 3.5 Hz/1.26 deg"]
    off_grid = s2.GridTally()
    assert s2.sweep_row("custom", df, {"thesis_grid": False, "i23_scale": 1000}, THRESHOLD, H, off_grid)["thesis"] == "–"
    assert off_grid.infeasible == []


def test_grid_rows_compare_generations_with_the_thesis_4_and_2():
    replay = pd.DataFrame({"reproduces": ["yes", "no", "yes"]})
    grid = s2.GridTally()
    grid.generations = [4, 1, 1]
    rows = s2.grid_rows(grid, H, replay, replay, replay.iloc[:1], replay.iloc[:1])
    assert [r["match"] for r in rows[:2]] == ["yes", "yes"] and rows[1]["ours"] == 2.0
    assert rows[2]["ours"] == "2/3" and rows[3]["ours"] == "1/1"
    grid.generations = [5, 1]
    assert [r["match"] for r in s2.grid_rows(grid, H, replay, replay, replay, replay)[:2]] == ["no", "no"]


def test_grid_time_sums_stage1_and_the_thesis_grid_sweeps_only():
    sweeps = {"a": {"thesis_grid": True}, "b": {"thesis_grid": True}, "c": {"thesis_grid": False}}
    row = s2.grid_time_row(10.0, {"a": 50.0, "b": 70.0, "c": 1000.0}, sweeps)
    assert row["ours"] == 130.0 and row["match"] == "no" and "2 stage-2 sweep jobs" in row["note"]
    assert s2.grid_time_row(10.0, {"a": 50.0, "b": 50.0, "c": 1000.0}, sweeps)["match"] == "yes"
