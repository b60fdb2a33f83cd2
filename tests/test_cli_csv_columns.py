"""The same data has the same CSV columns whichever command wrote it.

`cpg simulate` on a controller's network and `cpg angles --cold` on the controller (from rest,
as `simulate` starts) run the same network from the same state: their ``spikes.csv`` must have
the same columns and, by construction, the same rows.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import yaml

from cpg.cli import main

CONTROLLER = Path(__file__).resolve().parent / "data" / "firmware" / "half_centre_controller.yaml"


def test_simulate_and_angles_write_the_same_spikes_csv(tmp_path, capsys):
    data = yaml.safe_load(CONTROLLER.read_text())
    network = tmp_path / "network.yaml"
    network.write_text(yaml.safe_dump({**data["network"], "name": "half_centre"}))
    assert main(["simulate", str(network), "--duration", "2", "--out", str(tmp_path / "s"), "--no-record"]) == 0
    assert main(["angles", str(CONTROLLER), "--cold", "--duration", "2", "--out", str(tmp_path / "a"),
                 "--no-record"]) == 0
    capsys.readouterr()
    simulated = pd.read_csv(tmp_path / "s" / "spikes.csv")
    ticked = pd.read_csv(tmp_path / "a" / "spikes.csv")
    assert list(simulated.columns) == list(ticked.columns) == ["step", "time_s", "neuron"]
    assert set(simulated.neuron) == {"CPG1", "CPG2"}  # names as in the file, not indices
    assert len(simulated) > 4
    pd.testing.assert_frame_equal(simulated, ticked)
    assert (simulated.time_s == simulated.step * data["network"]["h"]).all()


def test_angles_csv_has_the_pipelines_command_table_columns(tmp_path, capsys):
    """`cpg angles` writes the columns of `RunResult.table` (the pipeline's gait CSVs), value for value."""
    from cpg.model.controller import load_controller
    from cpg.sim.backends import make_instance

    human = CONTROLLER.with_name("human_combined_controller.yaml")
    assert main(["angles", str(human), "--duration", "12", "--out", str(tmp_path), "--no-record"]) == 0
    capsys.readouterr()
    written = pd.read_csv(tmp_path / "angles.csv")
    ctl = load_controller(human)
    table = pd.DataFrame(make_instance(ctl, "numba").run(600).table(ctl.joint_names))  # 12 s of 20 ms ticks
    assert list(written.columns) == list(table.columns) == ["tick", "time_s", "left_hip_deg", "left_knee_deg",
                                                            "right_hip_deg", "right_knee_deg"]
    pd.testing.assert_frame_equal(written, table, check_exact=True)  # crosses the 500-tick chunks of the command


def test_a_run_that_fails_midway_leaves_no_empty_out_dir(tmp_path, capsys):
    """CPG1 with b = -300 diverges at update 1384 (found by tests/test_fuzz_controllers.py): after the checks,
    after --out was made; the failed run removes the directory it made, as a refusal before any work does."""
    data = yaml.safe_load(CONTROLLER.read_text())
    data["network"]["neurons"][0]["b"] = -300.0
    controller = tmp_path / "diverging.yaml"
    controller.write_text(yaml.safe_dump(data))
    network = tmp_path / "network.yaml"
    network.write_text(yaml.safe_dump({**data["network"], "name": "diverging"}))
    for argv in (["angles", str(controller), "--duration", "4"], ["simulate", str(network), "--duration", "4"]):
        out = tmp_path / argv[0]
        assert main([*argv, "--out", str(out), "--no-record"]) == 1
        err = capsys.readouterr().err
        assert "diverged at" in err and len(err.splitlines()) == 1, err
        assert not out.exists()
    kept = tmp_path / "kept"
    kept.mkdir()
    (kept / "older.csv").write_text("an older file\n")
    assert main(["angles", str(controller), "--duration", "4", "--out", str(kept), "--no-record"]) == 1
    assert sorted(p.name for p in kept.iterdir()) == ["older.csv"]  # a directory the user had stays, with its files


def test_hw_plan_csv_has_the_columns_and_times_of_angles_csv(tmp_path, capsys):
    """`cpg hw run`'s plan.csv (a controller's commands, simulated on the host) is the same data as `cpg angles`'
    angles.csv: the same columns, ticks, times and angles; a playback table's plan has the same shape too."""
    from cpg.hardware.plan import load_controller_plan, load_table

    human = CONTROLLER.with_name("human_combined_controller.yaml")
    assert main(["angles", str(human), "--duration", "3", "--out", str(tmp_path / "a"), "--no-record"]) == 0
    capsys.readouterr()
    angles = pd.read_csv(tmp_path / "a" / "angles.csv")
    load_controller_plan(human, 3.0).write_csv(tmp_path / "plan.csv", len(angles))
    plan = pd.read_csv(tmp_path / "plan.csv")
    assert list(plan.columns) == list(angles.columns) == ["tick", "time_s", "left_hip_deg", "left_knee_deg",
                                                          "right_hip_deg", "right_knee_deg"]
    pd.testing.assert_frame_equal(plan, angles, check_exact=True)
    table = tmp_path / "table.csv"
    table.write_text("left_hip_deg,left_knee_deg,right_hip_deg,right_knee_deg\n10,150,-10,160\n-10,160,10,150\n")
    load_table(table).write_csv(tmp_path / "table_plan.csv", 5)
    cycled = pd.read_csv(tmp_path / "table_plan.csv")
    assert list(cycled.columns) == list(angles.columns)
    assert list(cycled.tick) == [0, 1, 2, 3, 4] and list(cycled.time_s) == [0.02, 0.04, 0.06, 0.08, 0.1]
    assert list(cycled.left_hip_deg) == [10.0, -10.0, 10.0, -10.0, 10.0]


def test_finalise_reads_plan_csv_old_and_new(tmp_path):
    """A journal with a plan.csv of before (run_tick, 6 decimals, no time_s) still finalises to the same plan recording."""
    from test_hardware_accounting import _journalled_run, sample

    from cpg.hardware.session import finalise
    from cpg.record import read_mcap

    _journalled_run(tmp_path, [sample(k) for k in range(1, 30)])
    new = read_mcap(tmp_path / "plan.mcap").joints
    plan = pd.read_csv(tmp_path / "plan.csv")
    assert list(plan.columns[:2]) == ["tick", "time_s"]
    old = plan.drop(columns=["time_s"]).rename(columns={"tick": "run_tick"})
    old.to_csv(tmp_path / "plan.csv", index=False, float_format="%.6f")
    finalise(tmp_path)
    again = read_mcap(tmp_path / "plan.mcap").joints
    assert list(again.t) == list(new.t) and len(new.t) > 20
    for joint, values in new.values.items():
        assert abs(again.values[joint] - values).max() <= 5e-7
