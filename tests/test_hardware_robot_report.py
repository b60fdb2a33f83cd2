"""The hardware report's closed-loop table (cpg.hardware.robot_report): one row per emulated chip, counted from
each run's samples.csv and plant.csv (hand-built runs, so every number is known)."""

import pandas as pd

from cpg.hardware import protocol as p
from cpg.hardware.robot_report import closed_loop_rows


def write_run(folder, n_running: int, switches: list[int], distance: tuple[float, float], lowest_hip: float):
    folder.mkdir()
    idle = {"state": [p.STATE_IDLE], "run_tick": [0], "switches": [0]}
    running = {"state": [p.STATE_CPG] * n_running, "run_tick": list(range(n_running)), "switches": switches}
    pd.DataFrame({k: idle[k] + running[k] for k in idle}).to_csv(folder / "samples.csv", index=False)
    pd.DataFrame({"distance_m": [distance[0], 0.5, distance[1]], "hip_height_m": [0.2, lowest_hip, 0.21]}).to_csv(
        folder / "plant.csv", index=False)


def test_a_row_per_chip_with_its_own_counts(tmp_path):
    write_run(tmp_path / "virtual", 4, [0, 1, 1, 3], (0.1, 0.9), 0.19)
    write_run(tmp_path / "qemu", 3, [2, 2, 2], (0.0, 0.4), 0.17)
    rows = closed_loop_rows({"virtual": tmp_path / "virtual", "qemu": tmp_path / "qemu"}, "c.yaml")
    assert [r["chip"] for r in rows] == ["host build", "Cortex-M3 (QEMU)"]
    assert [(r["samples"], r["expected"]) for r in rows] == [(4, 4), (3, 3)]
    assert rows[0]["distance_m"] == 0.9 - 0.1 and rows[1]["distance_m"] == 0.4
    assert [r["lowest_hip_m"] for r in rows] == [0.19, 0.17]
    assert [r["foot_switch_changes"] for r in rows] == [2, 0]  # 0->1, 1->3; a constant 2 never changes
    assert {r["controller"] for r in rows} == {"c.yaml"}


def test_a_lost_sample_shows_as_fewer_samples_than_expected(tmp_path):
    write_run(tmp_path / "virtual", 4, [0, 0, 0, 0], (0.0, 0.0), 0.2)
    samples = pd.read_csv(tmp_path / "virtual" / "samples.csv")
    samples.drop(index=2).to_csv(tmp_path / "virtual" / "samples.csv", index=False)  # run tick 1 lost
    (row,) = closed_loop_rows({"virtual": tmp_path / "virtual"}, "c.yaml")
    assert (row["samples"], row["expected"]) == (3, 4)
