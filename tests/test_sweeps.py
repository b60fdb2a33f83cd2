"""Sweep logic (behavioural memory order) on stub objectives, tables, replay, statistics."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cpg.protocols.sweeps as sweeps
from cpg.errors import UserError
from cpg.io.tables import read_table
from cpg.search.ga import BreederGA, Search, Termination, Problem, search_from_settings
from cpg.protocols.sweeps import Target

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "thesis"


def test_memory_sweep_seeds_each_target_with_the_previous_best():
    first_members = []

    def problem_for(target):
        def f(X):
            if X.shape[0] == 200:
                first_members.append(X[0].copy())
            return np.abs(np.log(np.abs(X)) - np.log(target.frequency_hz)).sum(axis=1)

        return Problem(f, ("a", "b"))

    ga = Search(BreederGA(), Termination(-np.inf, 2))
    targets = [Target(2.0), Target(7.0), Target(0.5)]
    out = sweeps.memory_sweep(targets, problem_for, [1.0, 1.0], ga, np.random.default_rng(0))
    np.testing.assert_array_equal(first_members[0], [1.0, 1.0])
    for k in (1, 2):
        np.testing.assert_array_equal(first_members[k], out[k - 1][1].best_genes)
        assert not np.array_equal(first_members[k], first_members[k - 1])


def test_stage2_sweep_starts_from_the_first_frequencys_oscillator(monkeypatch):
    seen = []

    def fake_phases(genes, osc, f, p, *, i23_scale, h, integrator):
        if genes.shape[0] == 200:
            seen.append((f, p, i23_scale, genes[0].copy(), osc.copy()))
        fitness = genes[:, 0]  # smallest vthresh wins: the best differs from the trial
        return type("S", (), {"fitness": fitness, "measured_phase_deg": np.full(len(genes), 42.0)})

    monkeypatch.setattr(sweeps, "phases", fake_phases)
    oscillators = {0.5: np.arange(1.0, 8.0), 1.0: np.arange(11.0, 18.0), 2.0: np.arange(21.0, 28.0)}
    targets = sweeps.phase_targets([1.0, 2.0], [90.0, 45.0])
    ga = Search(BreederGA(), Termination(-np.inf, 1))
    res = sweeps.stage2_sweep(targets, oscillators, ga, np.random.default_rng(1), i23_scale=1000.0)
    assert [(f, p) for f, p, *_ in seen] == [(1.0, 90.0), (1.0, 45.0), (2.0, 90.0), (2.0, 45.0)]
    np.testing.assert_array_equal(seen[0][3], oscillators[1.0])  # first trial: that frequency's oscillator
    for k in range(1, 4):
        np.testing.assert_array_equal(seen[k][3], res[k - 1].ga.best_genes)  # then the previous best
    assert [s[4][0] for s in seen] == [11.0, 11.0, 21.0, 21.0]  # CPG1/CPG2 = the target frequency's oscillator
    assert all(s[2] == 1000.0 for s in seen) and res[0].measured == 42.0
    table = sweeps.stage2_table(res)
    assert list(table.columns) == list(sweeps.STAGE2_COLUMNS) and (table["I23_scale"] == 1000.0).all()


def test_stage2_sweep_names_a_missing_oscillator_before_working():
    with pytest.raises(UserError, match="no stage-1 oscillator for 1.1 Hz.*extra_frequencies_hz"):
        sweeps.stage2_sweep([Target(1.1, 37.0)], {1.0: np.ones(7)}, Search(BreederGA(), Termination(1, 1)),
                            np.random.default_rng(0))


def test_stage1_sweep_on_the_real_objective_meets_the_first_target_and_chains():
    trial = pd.read_csv(DATA / "table10_stage1_trial_solution.csv").iloc[0].to_numpy(float)
    ga = Search(BreederGA(), Termination(9e-6, 10))
    res = sweeps.stage1_sweep([0.5, 0.75], trial, ga, sweeps.sweep_rng(0, "stage1"))
    table = sweeps.stage1_table(res)
    assert list(table.columns) == list(sweeps.STAGE1_COLUMNS)
    assert (table["fitness_s2"] < 9e-6).all()
    # fitness < 9e-6 s^2 means both half periods within 3 ms: the measured frequency is close
    np.testing.assert_allclose(table["measured_frequency_hz"], [0.5, 0.75], rtol=0.01)


def test_sweep_rng_depends_on_seed_and_name_only():
    a = sweeps.sweep_rng(3, "phase90").random(4)
    assert a.tobytes() == sweeps.sweep_rng(3, "phase90").random(4).tobytes()
    assert a.tobytes() != sweeps.sweep_rng(4, "phase90").random(4).tobytes()
    assert a.tobytes() != sweeps.sweep_rng(3, "phase45").random(4).tobytes()


def test_tables_round_trip_bit_for_bit(tmp_path):
    values = np.array([1 / 3, 2.0**-40, 1e300 / 7, -123456789.123456789])
    df = pd.DataFrame({"frequency_hz": [0.5, 0.75, 1.0, 1.1], "x": values, "generations": [1, 2, 3, 10]})
    sweeps.write_table(df, tmp_path / "t.csv")
    back = read_table(tmp_path / "t.csv", ["frequency_hz", "x", "generations"])
    assert back["x"].to_numpy().tobytes() == values.tobytes()
    assert back["generations"].dtype.kind == "i"


def test_read_table_names_file_row_and_column(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("frequency_hz,a\n0.5,1\n0.75,abc\n")
    with pytest.raises(UserError, match="bad.csv: row 3, column 'a': 'abc' is not a number"):
        read_table(p, ["frequency_hz", "a"])
    with pytest.raises(UserError, match="missing column"):
        read_table(p, ["frequency_hz", "b"])


def test_best_phase_fitness_is_the_step_quantisation_limit():
    # 3.25 Hz: the phase moves in 360 * 3.25 * 0.002 = 2.34 deg steps; 38 steps = 88.92 deg
    assert sweeps.best_phase_fitness(3.25, 90.0) == pytest.approx((90 - 88.92) ** 2)
    assert sweeps.best_phase_fitness(1.0, 90.0) == pytest.approx(0.0, abs=1e-20)  # 125 steps of 0.72 deg
    assert sweeps.best_phase_fitness(2.0, 46.0) == pytest.approx((46 - 46.08) ** 2)  # 32 steps of 1.44 deg


def test_replay_of_table12_slow_rows_fail_fast_rows_reproduce():
    """docs/model.md#stage-1-oscillations: the two-decimal table12 cannot reproduce 0.5 and 0.75 Hz; the fast rows do."""
    t12 = pd.read_csv(DATA / "table12_stage1_frequency.csv")
    rep = sweeps.replay_stage1(t12, threshold=9e-6)
    by_f = dict(zip(rep["frequency_hz"], rep["reproduces"]))
    assert by_f[0.5] == "no" and by_f[0.75] == "no"
    assert all(by_f[f] == "yes" for f in (1.5, 2.0, 2.5, 3.0, 3.5))


def test_seed_statistics_counts_success_and_generations():
    a = pd.DataFrame({"frequency_hz": [1.0, 2.0], "fitness_s2": [1e-6, 1e-3], "generations": [2, 10]})
    b = pd.DataFrame({"frequency_hz": [1.0, 2.0], "fitness_s2": [2e-6, 5e-6], "generations": [4, 3]})
    c = pd.DataFrame({"frequency_hz": [1.0, 2.0], "fitness_s2": [3e-6, 1e-6], "generations": [1, 5]})
    st = sweeps.seed_statistics({0: a, 1: b, 2: c}, ["frequency_hz"], "fitness_s2", 9e-6)
    assert st["seeds"].tolist() == [3, 3]
    assert st["success_rate"].tolist() == pytest.approx([1.0, 2 / 3])
    assert st["generations_median"].tolist() == [2.0, 5.0] and st["generations_max"].tolist() == [4, 10]


def test_search_from_settings_rejects_unknown_settings():
    ga = search_from_settings({"population": 50}, 1.0, 10)
    assert ga.algorithm.population == 50 and ga.termination == Termination(1.0, 10)
    assert search_from_settings(None, 1.0, 10).algorithm == BreederGA()
    with pytest.raises(UserError, match=r"^stage1\.ga: unknown setting.*popsize"):
        search_from_settings({"popsize": 50}, 1.0, 10, "stage1.ga")


def test_the_schemas_breeder_settings_are_the_gas_own():
    """The config schema spells the GA settings a second time ($defs.breeder): the same names, and
    where it states a default, BreederGA's."""
    from cpg.io.config import DEFAULT_SCHEMA
    from cpg.io.yaml import read_yaml
    from cpg.search.ga import GA_SETTINGS

    breeder = read_yaml(DEFAULT_SCHEMA, "schema")["$defs"]["breeder"]["properties"]
    assert tuple(breeder) == GA_SETTINGS
    defaults = {k: v["default"] for k, v in breeder.items() if "default" in v}
    assert defaults and all(getattr(BreederGA(), k) == v for k, v in defaults.items())
