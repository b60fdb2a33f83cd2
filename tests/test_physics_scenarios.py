"""Disturbance scenarios and validation helpers (cpg.physics.disturbance, cpg.physics.validation)."""

import math
from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.disturbance import run_scenarios, scenario_duration_s, scenario_set, survival_table
from cpg.physics.simulate import Disturbance
from cpg.physics.validation import dspic_commands, miscaled
from cpg.robot import JOINTS, load_geometry, load_servos
from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
STRAIGHT = {"left_hip": 0.0, "left_knee": 180.0, "right_hip": 0.0, "right_knee": 180.0}
CFG = {"seed": 21, "push_after_s": 1.0, "push_strides": 3, "push_phases": 8, "push_duration_s": 0.02,
       "push_n_s": [0.02, -0.1], "after_push_s": 1.0, "slopes_deg": [5.0, -5.0], "frictions": [0.3, 1.0],
       "payload_fractions": [0.5, 1.0], "step_down_m": 0.01, "step_at_m": 0.1}


def test_scenario_set_is_complete_seeded_and_deterministic():
    a = scenario_set(CFG, 1.5, 0.02, 0.212)
    kinds = [s.kind for s in a]
    assert kinds.count("nominal") == 1 and kinds.count("push") == 16 and kinds.count("slope") == 2
    assert kinds.count("friction") == 2 and kinds.count("payload") == 2 and kinds.count("step") == 1
    again = scenario_set(CFG, 1.5, 0.02, 0.212)
    assert [s.disturbance for s in a] == [s.disturbance for s in again]
    pushes = [s for s in a if s.kind == "push"]
    period = 1 / 1.5
    for s in pushes:  # in one of the 3 strides after 1 s, at its phase
        stride = (s.disturbance.push_at_s - 0.02 - 1.0) / period - s.phase
        assert stride == pytest.approx(round(stride), abs=1e-9) and 0 <= round(stride) < 3
    other = scenario_set({**CFG, "seed": 22}, 1.5, 0.02, 0.212)
    assert [s.disturbance for s in other] != [s.disturbance for s in a]  # the seed picks the strides
    payload = [s for s in a if s.kind == "payload"]
    assert [s.settings["payload_kg"] for s in payload] == pytest.approx([0.106, 0.212])
    assert scenario_duration_s(CFG, 0.5) == pytest.approx(1.0 + 4 * 2.0 + 1.0)
    with pytest.raises(UserError, match="frequency"):
        scenario_set(CFG, 0.0, 0.0, 0.2)


def test_a_push_gives_the_pole_and_robot_its_angular_momentum():
    # lifted clear of the floor, no gravity, the servos holding the legs straight: an impulse J along the path at
    # the hip (radius r = L cos e from the yaw axis) spins pole and robot about the vertical through the pivot,
    # I omega = J r with I = m_pole r^2 / 3 + m_robot r^2 (the robot about a point at r: its own extent is
    # 30 mm laterally, a 0.1 % correction)
    import mujoco

    from cpg.physics.simulate import _mujoco_angles, servo_torques

    sim = Simulator(GEO, SERVOS, PhysicsSettings())
    m = sim.model
    m.opt.gravity[:] = 0.0
    cmd = Commands.constant(STRAIGHT, 0.2)
    d = sim.initial_state(cmd.angles_deg[0])
    e = 0.1
    d.qpos[sim.elevation] = e  # 10 cm up
    mujoco.mj_forward(m, d)
    push = Disturbance(push_n_s=0.05, push_at_s=0.05, push_duration_s=0.02)
    dt = m.opt.timestep
    schedule = sim._push_schedule(push, cmd.t0_s, dt, 200)
    assert schedule.sum() * dt == pytest.approx(0.05)  # the impulse is J exactly
    hold = _mujoco_angles(cmd.angles_deg[0])
    for k in range(200):
        d.ctrl[:] = servo_torques(hold - d.qpos[sim.joint_qpos], d.qvel[sim.joint_dof], sim.stall, sim.no_load,
                                  sim.dead_zone, sim.full_drive, sim.rate)[0]
        sim._apply_external(d, None, schedule[k])
        mujoco.mj_step(m, d)
    r = 1.0 * math.cos(e)
    omega = d.qvel[m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "pole_yaw")]]
    assert omega == pytest.approx(0.05 * r / (0.2 * r**2 / 3 + 0.212 * r**2), rel=0.01)


def test_scenarios_judge_survival_on_a_standing_robot():
    # pitch free, standing: 0.01 N s is below the stumps' tipping limit (0.03 N s, test_physics_model), 0.1 above
    cfg = {**CFG, "push_n_s": [0.01, 0.1], "push_phases": 1, "push_strides": 1, "push_after_s": 0.3,
           "after_push_s": 0.7, "slopes_deg": [], "frictions": [], "payload_fractions": [], "step_down_m": 0.0}
    cmd = Commands.constant(STRAIGHT, scenario_duration_s(cfg, 1.0))
    scenarios = scenario_set(cfg, 1.0, cmd.t0_s, 0.212)
    rows = run_scenarios(GEO, SERVOS, PhysicsSettings(pitch="free"), cmd, scenarios, settle_s=0.1,
                         fall_hip_height_m=0.1, fall_pitch_rad=1.0)
    assert [r["survived"] for r in rows] == [True, True, False]
    table = {(r["kind"], r["value"]): r["survival_pct"] for r in survival_table(rows)}
    assert table == {("nominal", 0.0): 100.0, ("push", 0.01): 100.0, ("push", 0.1): 0.0}


def test_miscaled_knee_reaches_140_when_commanded_120():
    cmd = Commands(np.array([[0, 120.0, 0, 120.0], [0, 180.0, 0, 150.0]]), 0.02)
    out = miscaled(cmd, "right_knee", 120.0, 140.0)
    np.testing.assert_allclose(out.angles_deg[:, JOINTS.index("right_knee")], [140.0, 160.0])  # 30 deg of flexion -> 20
    np.testing.assert_array_equal(out.angles_deg[:, JOINTS.index("left_knee")], [120.0, 180.0])
    with pytest.raises(UserError, match="knee_fault"):
        miscaled(cmd, "right_knee", 180.0, 140.0)


def test_dspic_commands_play_the_controller_ticks_at_40_ms():
    from cpg.model.controller import load_controller

    path = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
    slow = dspic_commands(path, 0.8, 0.04, backend="reference")
    ctl = load_controller(path)
    ticks = make_instance(ctl, backend="reference").run(20).commands_deg
    order = [ctl.joint_names.index(j) for j in JOINTS]
    assert slow.tick_s == 0.04 and len(slow.angles_deg) == 20
    np.testing.assert_array_equal(slow.angles_deg, ticks[:, order])  # the same sequence, twice as slow


def test_push_ladder_is_complete_deterministic_and_monotone_on_a_standing_robot():
    # pitch free, standing on its stumps: the tipping impulse over the stumps' edge is 0.030 N s (test_physics_model),
    # so a doubling ladder survives 0.01 and 0.02 and fells every phase at 0.04; the rungs above a total fall are not
    # run (they count as falls). Survival is monotone here because tipping is a threshold in the impulse; on a walking
    # gait it need not be (a larger push can land the swing foot sooner), so the ladder reports each rung as run.
    from cpg.physics.disturbance import push_ladder

    cfg = {**CFG, "push_n_s": [0.01, 0.02, 0.04, 0.08, 0.16, -0.01], "push_phases": 2, "push_strides": 1,
           "push_after_s": 0.3, "after_push_s": 0.5, "slopes_deg": [], "frictions": [], "payload_fractions": [],
           "step_down_m": 0.0}
    cmd = Commands.constant(STRAIGHT, scenario_duration_s(cfg, 1.0))
    scenarios = scenario_set(cfg, 1.0, cmd.t0_s, 0.212)
    assert len(scenarios) == 1 + 6 * 2  # every rung at every phase
    runs = [run_scenarios(GEO, SERVOS, PhysicsSettings(pitch="free"), cmd, scenarios, settle_s=0.1,
                          fall_hip_height_m=0.1, fall_pitch_rad=1.0, period_s=1.0) for _ in range(2)]
    assert runs[0] == runs[1]  # deterministic
    rows = runs[0]
    forward, backward = push_ladder(rows)
    assert forward["direction"] == "forward" and backward["direction"] == "backward"
    survival = [g["survival_pct"] for g in forward["rungs"]]
    assert survival == [100.0, 100.0, 0.0, 0.0, 0.0]
    assert all(a >= b for a, b in zip(survival, survival[1:]))  # monotone in the impulse
    assert [g["simulated"] for g in forward["rungs"]] == [2, 2, 2, 0, 0]  # the ladder stops at the total fall
    assert forward["fell90_n_s"] == 0.04 and forward["lost_footing90_n_s"] == 0.04
    assert forward["largest_survived_n_s"] == [0.02, 0.02] and forward["cap_n_s"] == 0.16
    assert backward["fell90_n_s"] is None and backward["largest_survived_n_s"] == [0.01, 0.01]
    skipped = [r for r in rows if r.get("simulated") is False]
    assert {r["value"] for r in skipped} == {0.08, 0.16} and not any(r["survived"] for r in skipped)
    nominal = rows[0]
    assert nominal["airborne_s"] == 0.0 and nominal["lost_footing"] is False  # standing: both stumps down


def test_longest_airborne_stretch():
    from cpg.physics.disturbance import longest_airborne_s

    contact = np.array([[1, 0], [0, 0], [0, 0], [0, 1], [0, 0], [0, 0], [0, 0], [1, 1]], dtype=bool)
    assert longest_airborne_s(contact, 0.001) == pytest.approx(0.003)
    assert longest_airborne_s(contact, 0.001, start=5) == pytest.approx(0.002)
    assert longest_airborne_s(np.ones((4, 2), dtype=bool), 0.001) == 0.0


def stepping(seconds: float, f: float = 1.0) -> Commands:
    """A stepping pattern (hips +-20 deg in antiphase, the swing knee bent to 140 deg), 20 ms ticks from t0 = 0.02."""
    t = np.arange(int(round(seconds / 0.02))) * 0.02
    s = np.sin(2 * np.pi * f * t)
    return Commands(np.stack([20 * s, 180 - 40 * np.clip(s, 0, None), -20 * s, 180 - 40 * np.clip(-s, 0, None)], axis=1),
                    0.02, 0.02)


@pytest.mark.parametrize("pitch", ["locked", "free"])
def test_pushes_on_the_batch_are_the_drivers(pitch):
    # the batch's survived, fell_at_s and distance are the driver's, bit for bit (walking on the pole, pushes that
    # it survives and, pitch free, ones that fell it; settling ends on a tick)
    cfg = {**CFG, "push_n_s": [0.05, 0.3, -0.3], "push_phases": 2, "push_strides": 1, "push_after_s": 0.4,
           "after_push_s": 0.4, "slopes_deg": [], "frictions": [], "payload_fractions": [], "step_down_m": 0.0}
    cmd = stepping(scenario_duration_s(cfg, 1.0))
    scenarios = scenario_set(cfg, 1.0, cmd.t0_s, 0.212)
    kw = dict(settle_s=0.1, fall_hip_height_m=0.1, fall_pitch_rad=1.0, period_s=1.0)
    settings = PhysicsSettings(pitch=pitch)
    driver = run_scenarios(GEO, SERVOS, settings, cmd, scenarios, **kw)
    batch = run_scenarios(GEO, SERVOS, settings, cmd, scenarios, batch_pushes=True, **kw)
    pushes = [k for k, r in enumerate(driver) if r["kind"] == "push" and r["pushed"]]
    assert pushes, "no push was simulated"
    for k in pushes:
        for key in ("survived", "fell_at_s", "distance_m"):
            assert batch[k][key] == driver[k][key], (driver[k]["name"], key)
        assert batch[k]["airborne_s"] is None and batch[k]["lost_footing"] == (True if not batch[k]["survived"] else None)
    assert any(driver[k]["distance_m"] != 0.0 for k in pushes)
    assert batch[0] == driver[0]  # the nominal is the driver's in both


def test_validation_row_summarises_every_gaits_ladder():
    from cpg.physics.validation import ladder_summary

    def lad(fell90, nominal_fell=False):
        rungs = [{"impulse_n_s": v} for v in (0.02, 0.64)]
        return [{"fell90_n_s": fell90, "nominal_fell": nominal_fell, "cap_n_s": 0.64, "rungs": rungs}] * 2

    assert "every gait falls undisturbed" in ladder_summary({"a": lad(0.0, True), "b": lad(0.0, True)})
    text = ladder_summary({"a": lad(None), "b": lad(None)})
    assert "2 gaits, 0.02-0.64 N s" in text and "fell90 > 0.64 N s" in text
    assert "a >cap/>cap, b 0.32/0.32" in ladder_summary({"a": lad(None), "b": lad(0.32)})
    assert ladder_summary({}) == ""


def test_ladder_rows_of_the_report():
    from cpg.physics.report import ladder_rows

    def ladder(fell90, nominal_fell=False, footing=True):
        rungs = [{"impulse_n_s": 0.02, "simulated": 2, "mean_distance_m": 0.5},
                 {"impulse_n_s": 0.64, "simulated": 2, "mean_distance_m": 0.1}]
        return [{"direction": "forward", "sign": 1.0, "phases": [0.0, 0.5], "rungs": rungs, "nominal_fell": nominal_fell,
                 "largest_survived_n_s": [0.64, 0.02], "fell90_n_s": fell90, "lost_footing90_n_s": fell90,
                 "cap_n_s": 0.64, "footing_measured": footing}]

    rows = ladder_rows([{"gait": "human_combined", "pitch": "locked", "ladder": ladder(None, footing=False)},
                        {"gait": "human_combined", "pitch": "free", "ladder": ladder(0.0, nominal_fell=True)},
                        {"gait": "canonical_1hz", "pitch": "locked", "ladder": ladder(0.32)}])
    assert [r["fell90 (N s)"] for r in rows] == ["> 0.64", "0 (falls undisturbed)", 0.32]
    assert rows[0]["lost footing 90 (N s)"] == "not measured (batched pushes)" and rows[2]["lost footing 90 (N s)"] == 0.32
    assert rows[0]["largest survived at phase 0.500 (N s)"] == 0.02 and rows[0]["runs"] == 4
    assert rows[0]["mean distance at the cap (m)"] == 0.1
