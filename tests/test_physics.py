"""The MuJoCo RedBot (cpg.physics): built from the tables, stands, holds static loads, measures slip."""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.gaits import periodic_commands, reshape_readout
from cpg.physics.metrics import gait_metrics, ideal_speed, slip_distance, support_fractions
from cpg.physics.simulate import slew_limited_setpoints
from cpg.robot import JOINTS, load_geometry, load_servos, static_torques

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")


@pytest.fixture(scope="module")
def sim():
    return Simulator(GEO, SERVOS)


def pose_of(lh, lk, rh, rk):
    return {"left_hip": lh, "left_knee": lk, "right_hip": rh, "right_knee": rk}


def test_model_has_the_tables_masses_and_lengths(sim):
    import mujoco

    m = sim.model
    body = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)  # noqa: E731
    assert m.body_mass[body("hip")] == pytest.approx(0.100)
    for leg in ("left", "right"):
        thigh, shin = body(f"{leg}_thigh"), body(f"{leg}_shin")
        assert m.body_mass[thigh] == pytest.approx(0.055) and m.body_mass[shin] == pytest.approx(0.031)
        assert m.body_ipos[thigh][2] == pytest.approx(-0.0175) and m.body_ipos[shin][2] == pytest.approx(-0.020)
        assert m.body_pos[shin][2] == pytest.approx(-0.100)  # thigh length: knee 100 mm below the hip
        sole = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_sole")
        assert m.site_pos[sole][2] == pytest.approx(-0.100)  # shin length
    assert sum(m.body_mass) == pytest.approx(0.1 + 2 * (0.055 + 0.031))
    for k, joint in enumerate(JOINTS):
        act = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
        assert tuple(m.actuator_forcerange[act]) == pytest.approx((-SERVOS[joint].max_torque_nm, SERVOS[joint].max_torque_nm))
    assert m.opt.timestep == pytest.approx(0.001)


def test_straight_legs_stand_still_with_no_torque(sim):
    traj = sim.run(Commands.constant(pose_of(0.0, 180.0, 0.0, 180.0), 2.0))
    assert traj.fell_at_s is None
    np.testing.assert_allclose(traj.hip_xz[-500:, 1], 0.2, atol=2e-3)  # two 100 mm segments; soft contact sinks ~1 mm
    assert np.abs(traj.hip_xz[:, 0]).max() < 1e-4
    assert np.abs(traj.torque_nm[-500:]).max() < 1e-3
    assert traj.contact[-500:].all()
    # both feet carry the weight of the whole robot
    np.testing.assert_allclose(traj.normal_force_n[-1].sum(), 9.81 * 0.272, rtol=0.01)


def test_static_torques_match_gravity_on_one_leg(sim):
    held = pose_of(0.0, 180.0, 30.0, 140.0)  # right leg lifted, thigh forward, shin 10 deg back
    traj = sim.run(Commands.constant(held, 2.0))
    assert traj.fell_at_s is None
    assert traj.contact[-1].tolist() == [True, False]
    achieved = {j: traj.joint_deg[-1:, k] for k, j in enumerate(JOINTS)}
    analytic = static_torques(achieved, GEO)
    for joint in ("right_hip", "right_knee"):
        k = JOINTS.index(joint)
        motor = -analytic[joint][0][0]  # statics: the servo balances gravity
        assert traj.torque_nm[-1, k] == pytest.approx(motor, rel=0.01)
    # the stance leg carries the weight straight down; the boom takes the lifted leg's moment
    assert np.abs(traj.torque_nm[-1, [0, 1]]).max() < 1e-3


def test_zero_hip_amplitude_does_not_move_forward(sim):
    t = np.arange(0, 4.0, 0.02)
    ph = 2 * np.pi * t
    left_knee = 180 - 40 * np.clip(np.cos(ph), 0, None)  # the sine gait's knees (below) ...
    right_knee = 180 - 40 * np.clip(-np.cos(ph), 0, None)
    still_hips = np.zeros_like(t)  # ... with the hips held: marching on the spot
    march = Commands(np.stack([still_hips, left_knee, still_hips, right_knee], axis=1), 0.02)
    traj = sim.run(march)
    assert traj.fell_at_s is None
    moved = traj.hip_xz[-1, 0] - traj.hip_xz[500, 0]
    walked = sim.run(sine_gait(4.0))
    walked_moved = walked.hip_xz[-1, 0] - walked.hip_xz[500, 0]
    # no forward progress (touch-down impacts let it creep back a little), far from the gait's
    assert moved < 0.005
    assert abs(moved) < 0.2 * walked_moved
    assert ideal_speed(march, GEO) == pytest.approx(0.0, abs=1e-12)


def test_slip_is_zero_for_a_pinned_foot_and_counts_sliding():
    contact = np.array([[True, False]] * 100)
    assert slip_distance(np.zeros((100, 2)), contact, 0.001).tolist() == [0.0, 0.0]
    speed = np.full((100, 2), 0.5)  # the right foot is in the air: its speed does not count
    np.testing.assert_allclose(slip_distance(speed, contact, 0.001), [0.05, 0.0])
    assert support_fractions(np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=bool)) == {
        "flight": 0.25, "single": 0.5, "double": 0.25}


def test_a_standing_foot_does_not_slip(sim):
    traj = sim.run(Commands.constant(pose_of(0.0, 180.0, 30.0, 140.0), 1.5))
    stance = traj.t_s > 0.5
    assert traj.contact[stance, 0].all()
    assert slip_distance(traj.slip_speed_m_s[stance], traj.contact[stance], traj.dt_s)[0] < 1e-5


def sine_gait(duration_s, f=1.0, amp=20.0):
    t = np.arange(0, duration_s, 0.02)
    ph = 2 * np.pi * f * t
    left_knee = 180 - 40 * np.clip(np.cos(ph), 0, None)  # each knee flexes while its hip swings forward
    right_knee = 180 - 40 * np.clip(-np.cos(ph), 0, None)
    return Commands(np.stack([amp * np.sin(ph), left_knee, -amp * np.sin(ph), right_knee], axis=1), 0.02)


def test_same_commands_same_trajectory(sim):
    a = sim.run(sine_gait(2.0))
    b = Simulator(GEO, SERVOS).run(sine_gait(2.0))
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.torque_nm, b.torque_nm)


def test_sine_gait_walks_forward_and_metrics_are_consistent(sim):
    cmd = sine_gait(4.0)
    traj = sim.run(cmd)
    res = gait_metrics(traj, cmd, GEO, SERVOS, settle_s=0.5, frequency_hz=1.0)
    assert res["speed_m_s"] > 0.05 and not res["fell"]
    assert sum(res["support"].values()) == pytest.approx(1.0)
    # glued feet: at most 4 L sin(A) f (a straight stance leg over the whole swing, test below)
    assert 0 < res["ideal_speed_m_s"] < 4 * 0.2 * np.sin(np.radians(20)) * 1.0
    for row in res["joints"].values():
        assert 0 <= row["saturation_pct"] <= 100 and row["torque_fraction"] <= 1 + 1e-9


def test_ideal_speed_of_a_straight_stance_leg():
    # the stance leg stays straight and sweeps +A -> -A, the swing leg (knee 120) is always higher: 4 L sin A per period
    f, amp = 1.0, 20.0
    t = np.arange(0, 1.0, 0.001)
    ph = 2 * np.pi * f * t
    hip = amp * np.sin(ph)
    stance_left = np.cos(ph) < 0  # the left hip moves back
    cmd = Commands(np.stack([hip, np.where(stance_left, 180, 120), -hip, np.where(stance_left, 120, 180)], axis=1), 0.001)
    assert ideal_speed(cmd, GEO) == pytest.approx(4 * 0.2 * np.sin(np.radians(amp)) * f, rel=0.01)


def test_slew_limit_ramps_at_the_servo_speed():
    sp = slew_limited_setpoints(np.array([[1.0], [1.0]]), np.array([0.0]), 20, np.array([0.01]))
    np.testing.assert_allclose(sp[:20, 0], 0.01 * np.arange(1, 21))
    np.testing.assert_allclose(sp[39, 0], 0.4)


def test_periodic_commands_repeat_the_last_period_and_identity_readout():
    t = np.arange(0, 2.0, 0.02)
    angles = np.stack([np.sin(2 * np.pi * t), 170 + np.cos(2 * np.pi * t), -np.sin(2 * np.pi * t), 175 + 0 * t], axis=1)
    cmd = periodic_commands(t, angles, 1.0, 5.0)
    assert cmd.angles_deg.shape == (250, 4) and cmd.t0_s == pytest.approx(1.0)
    np.testing.assert_allclose(cmd.angles_deg[:50], angles[50:], atol=1e-12)
    np.testing.assert_allclose(cmd.angles_deg[100:150], angles[50:], atol=1e-12)
    same = reshape_readout(cmd, 1.0)
    np.testing.assert_allclose(same.angles_deg, cmd.angles_deg, atol=1e-12)
    wider = reshape_readout(cmd, 1.0, hip_amplitude=2.0, knee_flexion=0.5, knee_shift_periods=0.25)
    assert np.ptp(wider.angles_deg[:, 0]) == pytest.approx(2 * np.ptp(cmd.angles_deg[:, 0]))
    # knee 170 + cos: shifted by a quarter period it becomes 170 + sin, then half the flexion
    np.testing.assert_allclose(wider.angles_deg[:, 1], 180 - 0.5 * (10 - np.sin(2 * np.pi * (1.0 + 0.02 * np.arange(250)))),
                               atol=2e-3)


def test_bad_settings_and_commands():
    with pytest.raises(UserError, match="pitch"):
        PhysicsSettings(pitch="wobbly")
    with pytest.raises(UserError, match="friction"):
        PhysicsSettings(friction=-1.0)
    with pytest.raises(UserError, match="ticks"):
        Commands(np.zeros((3, 2)), 0.02)
    with pytest.raises(UserError, match="less than one period"):
        periodic_commands(np.arange(0, 0.5, 0.02), np.zeros((25, 4)), 1.0, 5.0)


def test_free_pitch_falls_without_the_boom():
    traj = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free")).run(sine_gait(3.0))
    assert traj.fell_at_s is not None


def summary_of(gait, speed, walks, slip_ok):
    return {"gait": gait, "metrics": {"speed_m_s": speed}, "verdict": {"walks": walks, "slip_ok": slip_ok}}


def test_best_gait_prefers_walking_with_low_slip():
    from cpg.physics.evaluate import best_gait

    gaits = [summary_of("a", 0.9, False, True), summary_of("b", 0.5, True, False), summary_of("c", 0.3, True, True)]
    assert best_gait(gaits)["gait"] == "c"
    assert best_gait(gaits[:2])["gait"] == "b"
    assert best_gait(gaits[:1])["gait"] == "a"


def test_search_fitness_rewards_speed_and_penalises_violations():
    from cpg.physics.search import fitness

    bounds = {"max_slip_per_m": 0.3, "max_saturation_pct": 5.0, "penalty_m_s": 1.0}
    ok = {"speed_m_s": 0.4, "ideal_speed_m_s": 0.5, "slip_per_m": 0.2, "saturation_pct": 2.0, "fell": False}
    assert fitness(ok, bounds) == pytest.approx(-0.4)
    slipping = {**ok, "slip_per_m": 0.6}  # twice the bound: one bound's worth of excess
    assert fitness(slipping, bounds) == pytest.approx(-0.4 + 1.0)
    saturating = {**ok, "saturation_pct": 15.0}  # 10 % over a 5 % bound
    assert fitness(saturating, bounds) == pytest.approx(-0.4 + 2.0)
    assert fitness({**ok, "fell": True}, bounds) == pytest.approx(0.6)
    assert fitness({**ok, "slip_per_m": float("inf")}, bounds) == pytest.approx(0.6)
    # walking backwards within every bound still breaks "walks"; so does too slow a walk
    assert fitness({**ok, "speed_m_s": -0.1}, bounds, 0.3) == pytest.approx(0.1 + 1.0)
    assert fitness({**ok, "speed_m_s": 0.1}, bounds, 0.3) == pytest.approx(-0.1 + 1.0)
    assert fitness(ok, bounds, 0.3) == pytest.approx(-0.4)


def test_controller_commands_tick_by_tick_match_a_batch_run():
    from cpg.model.controller import load_controller
    from cpg.physics.gaits import controller_commands

    path = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
    cmd = controller_commands(path, 0.4, backend="reference")
    ctl = load_controller(path)
    batch = ctl.make_instance(backend="reference").run(20).commands_deg
    order = [ctl.joint_names.index(j) for j in JOINTS]
    np.testing.assert_array_equal(cmd.angles_deg, batch[:, order])
    assert cmd.tick_s == ctl.servo_tick_s and cmd.t0_s == ctl.servo_tick_s  # tick 0 is stamped at its end
    with pytest.raises(UserError, match="less than one servo tick"):
        controller_commands(path, 0.001, backend="reference")


def test_physics_recording_round_trip(sim, tmp_path):
    from cpg.physics.recording import record_physics
    from cpg.record import read_mcap, run_metadata

    cmd = sine_gait(0.4)
    cmd.t0_s = 1.0  # the gait's own time axis: the recording starts where the commands do
    traj = sim.run(cmd)
    record_physics(traj, tmp_path / "run.mcap", None, run_metadata("physics", source="physics"))
    rec = read_mcap(tmp_path / "run.mcap")
    assert rec.source == "physics"
    ticks = slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)
    np.testing.assert_array_equal(rec.joints.t, traj.t_s[ticks])
    assert rec.joints.t[0] == pytest.approx(1.02)
    for k, joint in enumerate(JOINTS):
        np.testing.assert_array_equal(rec.joints.values[joint], traj.joint_deg[ticks, k])
        np.testing.assert_array_equal(rec.scalars["/physics/commands"].values[joint], traj.command_deg[ticks, k])
    np.testing.assert_array_equal(rec.scalars["/physics/contacts"].values["left_normal_N"], traj.normal_force_n[ticks, 0])
    np.testing.assert_array_equal(rec.legs["left"][:, 2], traj.points_xz[:, 0, 2])  # sole positions
