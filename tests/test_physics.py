"""The MuJoCo RedBot (cpg.physics): built from the tables, stands, holds static loads, measures slip, judges gaits."""

from pathlib import Path

import math

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.gaits import periodic_commands, reshape_readout
from cpg.physics.metrics import (ballistic_flight_need, debounced, gait_metrics, ideal_speed, kinematic_flight_need, slip_distance, step_pattern,
                                 support_fractions, verdict)
from cpg.physics.simulate import pwm_setpoints
from cpg.robot import JOINTS, load_geometry, load_servos, static_torques
from cpg.sim.backends import make_instance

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
    assert m.body_mass[body("torso")] == pytest.approx(0.040)  # the assumed hip section
    assert m.body_mass[body("pole")] == pytest.approx(0.200)  # its weight on the hips: the table's 100 g
    for leg in ("left", "right"):
        thigh, shin = body(f"{leg}_thigh"), body(f"{leg}_shin")
        assert m.body_mass[thigh] == pytest.approx(0.055) and m.body_mass[shin] == pytest.approx(0.031)
        assert m.body_ipos[thigh][2] == pytest.approx(-0.0175) and m.body_ipos[shin][2] == pytest.approx(-0.020)
        assert m.body_pos[shin][2] == pytest.approx(-0.100)  # thigh length: knee 100 mm below the hip
        sole = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_sole")
        assert m.site_pos[sole][2] == pytest.approx(-0.100)  # shin length to the stump's sole
    for k, joint in enumerate(JOINTS):
        act = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
        assert tuple(m.actuator_ctrlrange[act]) == pytest.approx((-SERVOS[joint].max_torque_nm, SERVOS[joint].max_torque_nm))
    assert m.opt.timestep == pytest.approx(0.001)


def test_straight_legs_stand_still_with_no_torque(sim):
    traj = sim.run(Commands.constant(pose_of(0.0, 180.0, 0.0, 180.0), 2.0))
    assert traj.fell_at_s is None
    np.testing.assert_allclose(traj.hip_xz[-500:, 1], 0.2, atol=2e-3)  # two 100 mm segments; soft contact sinks ~1 mm
    assert np.abs(traj.hip_xz[:, 0]).max() < 1e-4
    assert np.abs(traj.torque_nm[-500:]).max() < 1e-3
    assert traj.contact[-500:].all()
    # both feet carry the robot (212 g) and half the uniform pole pivoting at its far end (100 g)
    np.testing.assert_allclose(traj.normal_force_n[-1].sum(), 9.81 * (0.212 + 0.100), rtol=0.01)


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
    # the stance leg carries the weight straight down; the locked pole takes the lifted leg's moment
    assert np.abs(traj.torque_nm[-1, [0, 1]]).max() < 0.02 * SERVOS["left_knee"].max_torque_nm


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


def test_a_slow_walk_is_no_faster_than_its_no_slip_speed_plus_its_slip(sim):
    cmd = sine_gait(6.0, f=0.5, amp=15.0)
    traj = sim.run(cmd)
    res = gait_metrics(traj, cmd, GEO, SERVOS, settle_s=0.5, frequency_hz=0.5)
    assert not res["fell"] and res["speed_m_s"] > 0
    duration = res["window_s"][1] - res["window_s"][0]
    # distance = glued stance-foot travel + what the feet slid (+ flight, which a 0.5 Hz walk hardly has)
    assert res["distance_m"] <= res["ideal_speed_m_s"] * duration + res["slip_m"] + 0.01
    # glued feet: at most 4 L sin(A) f (a straight stance leg over the whole swing, test below)
    assert 0 < res["ideal_speed_m_s"] < 4 * 0.2 * np.sin(np.radians(15)) * 0.5


def test_ideal_speed_of_a_straight_stance_leg():
    # the stance leg stays straight and sweeps +A -> -A, the swing leg (knee 120) is always higher: 4 L sin A per period
    f, amp = 1.0, 20.0
    t = np.arange(0, 1.0, 0.001)
    ph = 2 * np.pi * f * t
    hip = amp * np.sin(ph)
    stance_left = np.cos(ph) < 0  # the left hip moves back
    cmd = Commands(np.stack([hip, np.where(stance_left, 180, 120), -hip, np.where(stance_left, 120, 180)], axis=1), 0.001)
    assert ideal_speed(cmd, GEO) == pytest.approx(4 * 0.2 * np.sin(np.radians(amp)) * f, rel=0.01)


def test_pwm_frames_hold_the_command_of_their_start():
    targets = np.arange(6, dtype=float)[:, None]  # one command per 20 ms tick
    np.testing.assert_array_equal(pwm_setpoints(targets, 20, 20)[:, 0], np.repeat(np.arange(6.0), 20))
    # 40 ms frames (the dsPIC): every other command is never seen
    np.testing.assert_array_equal(pwm_setpoints(targets, 20, 40)[:, 0], np.repeat([0.0, 2.0, 4.0], 40))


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
    with pytest.raises(UserError, match="pwm_period_s"):
        PhysicsSettings(pwm_period_s=0.0205)
    with pytest.raises(UserError, match="full_drive_error_deg"):
        PhysicsSettings(gear_play_deg=12.0)
    with pytest.raises(UserError, match="unknown key"):
        PhysicsSettings.from_config({"frictoin": 0.5})
    with pytest.raises(UserError, match="ticks"):
        Commands(np.zeros((3, 2)), 0.02)
    with pytest.raises(UserError, match="less than one period"):
        periodic_commands(np.arange(0, 0.5, 0.02), np.zeros((25, 4)), 1.0, 5.0)


RULES = {"min_strides": 20, "max_flight_excess_pp": 2.0, "speed_fraction": [0.5, 1.2], "min_alternating_share": 0.9,
         "landings_per_period": [0.9, 1.1], "max_slip_per_m": 0.3, "max_saturation_pct": 5.0}


def constructed(**over):
    """Metrics of a clean walk (every check holds by construction), with `over` changed."""
    walk = {"strides": 25.0, "fell": False, "alternating_share": 1.0, "landings_per_period": [1.0, 1.0],
            "flight_excess_pp": 0.5, "speed_m_s": 0.2, "ideal_speed_m_s": 0.25, "slip_per_m": 0.1,
            "saturation_pct": 1.0, "torque_fraction": 0.5}
    return {**walk, **over}


@pytest.mark.parametrize("case, over, failed", [
    ("walk", {}, []),
    ("hop", {"flight_excess_pp": 12.0, "speed_m_s": 0.35}, ["no_hop", "speed_in_range"]),
    ("shuffle", {"landings_per_period": [0.0, 0.0], "alternating_share": 0.0}, ["alternating"]),
    ("fall", {"fell": True}, ["no_fall"]),
    ("limp", {"landings_per_period": [1.0, 2.0], "alternating_share": 0.66}, ["alternating"]),
    ("short", {"strides": 5.0}, ["enough_strides"]),
    ("slow", {"speed_m_s": 0.1}, ["speed_in_range"]),
    ("backwards", {"speed_m_s": -0.2}, ["speed_in_range"]),
])
def test_verdict_chain_on_constructed_gaits(case, over, failed):
    v = verdict(constructed(**over), RULES)
    assert v["failed"] == failed and v["walks"] == (not failed)


def test_step_pattern_counts_alternating_landings_and_ignores_chatter():
    dt, f = 0.001, 1.0
    t = np.arange(0, 4.0, dt)
    left = (t % 1.0) < 0.6  # each foot down 60 % of the period, half a period apart
    right = ((t + 0.5) % 1.0) < 0.6
    contact = np.stack([left, right], axis=1)
    clean = step_pattern(contact, dt, f, debounce_s=0.03)
    assert clean["alternating_share"] == 1.0
    # the left foot starts down and lands at 1, 2, 3 s; the right starts down and lands at 0.5, 1.5, 2.5, 3.5 s
    np.testing.assert_allclose(clean["landings_per_period"], [0.75, 1.0])
    chattering = contact.copy()
    chattering[250:252, 0] = False  # a 2 ms contact loss in the middle of a stance
    assert debounced(chattering, dt, 0.03)[:, 0].tolist() == contact[:, 0].tolist()
    assert step_pattern(chattering, dt, f, debounce_s=0.03) == clean
    assert step_pattern(chattering, dt, f, debounce_s=0.0)["landings_per_period"][0] == pytest.approx(1.0)


def test_kinematic_flight_need_of_a_knee_square_wave():
    # both knees 140 <-> 180 every half period: the glued hip jumps by 2 L (1 - cos 20 deg) within one tick,
    # so the tick after each rise (decelerating) and the tick of each drop (falling) are below -g: 2 per period
    n, tick = 200, 0.02
    k = np.arange(n)
    knees = np.where((k // 25) % 2 == 0, 140.0, 180.0)
    cmd = Commands(np.stack([0 * knees, knees, 0 * knees, knees], axis=1), tick)
    jump = 2 * 0.1 * (1 - np.cos(np.radians(20)))
    assert jump / tick**2 > 9.81
    edges = 7  # 4 rises and 3 drops inside 200 ticks
    assert kinematic_flight_need(cmd, GEO) == pytest.approx(edges / (n - 2))


@pytest.mark.parametrize("fall", [9.81, 11.0])
def test_ballistic_flight_need_is_the_flight_of_a_thrown_body(fall):
    # straight hips; the knees extend so the glued hip (L1 + L2 cos(180 - knee)) rises at a constant 0.3 m/s, then
    # holds: the legs stop within one tick (decelerating at v / tick > g), the body leaves them and flies on
    tick, v = 0.02, 0.3
    z = np.concatenate([np.full(10, 0.16), 0.16 + v * tick * np.arange(1, 6), np.full(90, 0.16 + 5 * v * tick)])
    angles = lambda z: 180.0 - np.degrees(np.arccos((z - 0.1) / 0.1))  # noqa: E731
    cmd = Commands(np.stack([0 * z, angles(z), 0 * z, angles(z)], axis=1), tick)
    # relative to the legs: (v / tick - g) up for one tick, then -g until it is back on them
    lift = v / tick - fall
    speed, gap = lift * tick, lift * tick**2 / 2
    flight = tick + (speed + math.sqrt(speed**2 + 2 * fall * gap)) / fall
    assert ballistic_flight_need(cmd, GEO, fall_m_s2=fall) == pytest.approx(flight / cmd.duration_s, abs=0.002 / cmd.duration_s)
    assert ballistic_flight_need(cmd, GEO, fall_m_s2=fall, debounce_s=flight + 0.01) == 0.0  # shorter than the debounce
    # the same rise braked gently (0.1 m/s less per tick: 5 m/s^2 < g): the body stays on the legs
    gentle = np.concatenate([np.full(10, 0.16), 0.16 + tick * np.cumsum([0.3, 0.2, 0.1]), np.full(90, 0.16 + 0.6 * tick)])
    soft = Commands(np.stack([0 * gentle, angles(gentle), 0 * gentle, angles(gentle)], axis=1), tick)
    assert ballistic_flight_need(soft, GEO, fall_m_s2=fall) == 0.0


def test_hop_detector_fires_on_a_commanded_hop_and_not_on_a_walk(sim):
    hop_ticks = np.arange(250)
    knees = np.where((hop_ticks // 10) % 2 == 0, 120.0, 180.0)  # both knees snap every 0.2 s: a hop at 2.5 Hz
    hop = Commands(np.stack([0 * knees, knees, 0 * knees, knees], axis=1), 0.02)
    hopped = gait_metrics(sim.run(hop), hop, GEO, SERVOS, settle_s=0.5, frequency_hz=2.5)
    assert hopped["flight_excess_pp"] > RULES["max_flight_excess_pp"]
    walk = sine_gait(6.0, f=0.5, amp=15.0)
    walked = gait_metrics(sim.run(walk), walk, GEO, SERVOS, settle_s=0.5, frequency_hz=0.5)
    assert walked["flight_need"] == 0.0
    assert walked["flight_excess_pp"] <= RULES["max_flight_excess_pp"]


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
    batch = make_instance(ctl, backend="reference").run(20).commands_deg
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
    switches = rec.scalars["/physics/switches"].values
    np.testing.assert_array_equal(switches["left_foot"], (traj.normal_force_n[ticks, 0] > 0.1).astype(float))
    assert set(np.unique(switches["right_foot"])) <= {0.0, 1.0}
    np.testing.assert_allclose(rec.scalars["/physics/body"].values["pitch_deg"], np.degrees(traj.pitch_rad[ticks]))
    # the standard channels (foxglove.JointStates, as rerun's MCAP importer decodes them): reached angles with
    # the servo torques as efforts on /joints/measured, the commands on /joints/commanded, in radians
    from test_record_foxglove import rerun_messages

    for topic, source in (("/joints/measured", traj.joint_deg), ("/joints/commanded", traj.command_deg)):
        rows = rerun_messages(tmp_path / "run.mcap", topic)
        assert len(rows) == len(rec.joints.t)
        for row, deg, torque in zip(rows[::7], source[ticks][::7], traj.torque_nm[ticks][::7]):
            (message,) = row["foxglove.JointStates:message"]
            for k, joint in enumerate(message["joints"]):
                assert joint["name"] == JOINTS[k]
                assert joint["position"] == pytest.approx(np.radians(deg[k]), rel=1e-12)
                assert joint["effort"] == (torque[k] if topic == "/joints/measured" else None)
