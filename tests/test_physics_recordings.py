"""Which disturbance and sensitivity runs are recorded (a recording costs more CPU than its run), and the hooks."""

from pathlib import Path

import pytest

from cpg.physics import Commands, PhysicsSettings
from cpg.physics import disturbance, sensitivity
from cpg.physics.disturbance import run_scenarios, scenario_duration_s, scenario_set
from cpg.robot import load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
STRAIGHT = {"left_hip": 0.0, "left_knee": 180.0, "right_hip": 0.0, "right_knee": 180.0}


def row(name, kind, value, survived=True, pushed=None):
    return {"name": name, "kind": kind, "value": value, "survived": survived,
            "pushed": kind == "push" if pushed is None else pushed}


def test_disturbance_sample_is_the_nominal_and_the_first_fall_else_the_strongest_push():
    rows = [row("nominal", "nominal", 0.0), row("push a", "push", 0.02), row("push b", "push", -0.1),
            row("push c", "push", 0.1), row("slope", "slope", 5.0, survived=False), row("step", "step", 0.01, False)]
    # the first fall and, no rung felling 90 %, the first push of the largest impulse
    assert disturbance.recording_sample(rows, "sample") == ["nominal", "slope", "push b"]
    ladder = [row("nominal", "nominal", 0.0)] + [row(f"push {v} {ph}", "push", v, survived=v < 0.1) for v in (0.05, 0.1)
                                                 for ph in range(2)]
    for r, ph in zip(ladder[1:], [0, 1, 0, 1]):
        r["phase"] = ph
    assert disturbance.recording_sample(ladder, "sample") == ["nominal", "push 0.1 0"]  # the fell90 push (and first fall)
    assert disturbance.recording_sample(rows, "all") == [r["name"] for r in rows]
    assert disturbance.recording_sample(rows, "none") == []
    standing = [r for r in rows if r["survived"]]
    assert disturbance.recording_sample(standing, "sample") == ["nominal", "push b"]  # first of the largest |impulse|
    # after a nominal fall the pushes copy the nominal's row (not simulated): never picked as "the first fall"
    fallen = [row("nominal", "nominal", 0.0, False), row("push a", "push", 0.1, False, pushed=False),
              row("slope", "slope", 5.0, survived=False)]
    assert disturbance.recording_sample(fallen, "sample") == ["nominal", "slope"]
    assert disturbance.recording_name("push +0.1 N s at phase 0.125") == "push_+0.1_N_s_at_phase_0.125"


def test_sensitivity_sample_is_the_base_and_the_run_moving_the_flight_most():
    rows = [{"parameter": "(base)", "factor": 1.0, "flight_excess_pp": 4.0},
            {"parameter": "friction", "factor": 0.5, "flight_excess_pp": 5.0},
            {"parameter": "friction", "factor": 2.0, "flight_excess_pp": -3.0},
            {"parameter": "deadband_deg", "factor": 2.0, "flight_excess_pp": 8.0}]
    assert sensitivity.recording_sample(rows, "sample") == [0, 2]  # |-3 - 4| = 7 beats |8 - 4| = 4
    assert sensitivity.recording_sample(rows, "all") == [0, 1, 2, 3]
    assert sensitivity.recording_sample(rows, "none") == []
    assert [sensitivity.recording_name(r) for r in rows[:2]] == ["base", "friction_x0.5"]


def test_run_scenarios_hands_every_simulated_run_to_on_run():
    cfg = {"seed": 21, "push_after_s": 0.2, "push_strides": 1, "push_phases": 2, "push_duration_s": 0.02,
           "push_n_s": [0.01], "after_push_s": 0.2, "slopes_deg": [], "frictions": [0.3], "payload_fractions": [],
           "step_down_m": 0.0, "step_at_m": 0.1}
    cmd = Commands.constant(STRAIGHT, scenario_duration_s(cfg, 2.0))
    scenarios = scenario_set(cfg, 2.0, cmd.t0_s, 0.212)
    seen = {}
    rows = run_scenarios(GEO, SERVOS, PhysicsSettings(), cmd, scenarios, settle_s=0.1, fall_hip_height_m=0.1,
                         fall_pitch_rad=1.0, on_run=lambda sc, traj, r: seen.__setitem__(sc.name, (traj, r)))
    assert list(seen) == [r["name"] for r in rows]
    for r in rows:
        traj, same = seen[r["name"]]
        assert same is r
        assert traj.t_s[-1] == pytest.approx(cmd.t0_s + cmd.duration_s)  # no fall: the whole run
        assert (traj.fell_at_s is None) == r["survived"]


def test_disturbance_baseline_records_the_sample_and_reruns_a_batched_push_on_the_driver():
    cfg = {"seed": 21, "push_after_s": 0.3, "push_strides": 1, "push_phases": 2, "push_duration_s": 0.02,
           "push_n_s": [0.01, 0.04, 0.08], "after_push_s": 0.5, "slopes_deg": [], "frictions": [], "payload_fractions": [],
           "step_down_m": 0.0, "step_at_m": 0.1, "record": "sample", "batch_pushes": True}
    cmd = Commands.constant(STRAIGHT, scenario_duration_s(cfg, 1.0))
    result, recorded = disturbance.disturbance_baseline(GEO, SERVOS, PhysicsSettings(pitch="free"), cmd, cfg, 1.0, settle_s=0.1,
                                                        fall_hip_height_m=0.1, fall_pitch_rad=1.0)
    rows = result["rows"]
    assert [name for name, _, _ in recorded] == disturbance.recording_sample(rows, "sample")
    assert [name for name, _, _ in recorded] == ["nominal", "push +0.04 N s at phase 0.000"]  # tips at 0.03 N s: fell90 0.04
    for name, row, traj in recorded:  # the batched push's driver re-run has the batch's outcome
        assert traj.fell_at_s == row["fell_at_s"]
    assert result["ladder"][0]["fell90_n_s"] == 0.04 and result["scenarios_cpu_s"] > 0
