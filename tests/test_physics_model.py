"""The RedBot model against physics computed independently: inertias, servo curves, free fall, a pendulum, tipping.

Expected values come from the documented assumptions (docs/physics.md) and table01 written out
here, and from textbook mechanics (parallel axes, compound pendulum, rigid-body tipping), not
from the code under test.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.simulate import Disturbance, servo_torques
from cpg.robot import JOINTS, load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
G = 9.81
# table01 at 6 V, written out: S9402 hips 0.785 N m, 0.10 s / 60 deg; S9602 knees 0.265 N m, 0.09 s / 60 deg
STALL = {"hip": 0.785, "knee": 0.265}
NO_LOAD = {"hip": (math.pi / 3) / 0.10, "knee": (math.pi / 3) / 0.09}
# docs/physics.md: torso 40 g box 40 mm deep x 80 mm tall (the hip section), centred 40 mm above the hip axis;
# pole 200 g, 1 m, uniform, pivoting at its far end; servo cases 35 mm along the limb x 20 mm sagittal
TORSO_PITCH_INERTIA = 0.040 * (0.04**2 + 0.08**2) / 12 + 0.040 * 0.04**2  # 9.07e-5 kg m^2
POLE_INERTIA_PIVOT = 0.2 * 1.0**2 / 3  # 0.0667 kg m^2
ROBOT_MASS = 0.040 + 2 * (0.055 + 0.031)  # 0.212 kg
STRAIGHT = {"left_hip": 0.0, "left_knee": 180.0, "right_hip": 0.0, "right_knee": 180.0}


def body(m, name):
    import mujoco

    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def dof(m, name):
    import mujoco

    return m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]


def inertia_about(m, d, bodies, point, axis):
    """Sum over bodies of the moment of inertia about the line through `point` along unit `axis` (parallel axes)."""
    total = 0.0
    for b in bodies:
        rot = d.ximat[b].reshape(3, 3) @ np.diag(m.body_inertia[b]) @ d.ximat[b].reshape(3, 3).T
        r = d.xipos[b] - point
        r_perp = r - (r @ axis) * axis
        total += axis @ rot @ axis + m.body_mass[b] * (r_perp @ r_perp)
    return total


def test_torso_and_pole_inertias_are_the_documented_ones():
    import mujoco

    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free"))
    m = sim.model
    d = sim.initial_state(np.array([STRAIGHT[j] for j in JOINTS]))
    hip = d.site_xpos[sim.hip_site].copy()
    lateral = np.array([0.0, 1.0, 0.0])
    torso = body(m, "torso")
    assert inertia_about(m, d, [torso], hip, lateral) == pytest.approx(TORSO_PITCH_INERTIA, rel=1e-6)
    pole = body(m, "pole")
    pivot = d.xpos[pole].copy()
    assert inertia_about(m, d, [pole], pivot, np.array([0.0, 0.0, 1.0])) == pytest.approx(POLE_INERTIA_PIVOT, rel=1e-4)
    # the joint-space mass matrix: the pitch hinge carries the torso plus both legs (straight, hanging) about the
    # hip axis, plus nothing of the pole; the yaw hinge the pole plus the whole robot about the vertical through the pivot
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    robot = [b for b in range(m.nbody) if b not in (0, body(m, "pole_yaw"), pole)]
    assert full[dof(m, "pitch"), dof(m, "pitch")] == pytest.approx(inertia_about(m, d, robot, hip, lateral), rel=1e-6)
    yaw_robot = inertia_about(m, d, robot, pivot, np.array([0.0, 0.0, 1.0]))
    assert full[dof(m, "pole_yaw"), dof(m, "pole_yaw")] == pytest.approx(POLE_INERTIA_PIVOT + yaw_robot, rel=1e-4)
    assert m.body_mass[robot].sum() == pytest.approx(ROBOT_MASS)


def stand_run(joint, setpoint_deg, load_nm, seconds, gravity=False):
    """A servo on the test stand driving one joint to `setpoint_deg` against a constant load torque."""
    import mujoco

    sim = Simulator(GEO, SERVOS, PhysicsSettings(mount="stand"))
    m = sim.model
    if not gravity:
        m.opt.gravity[:] = 0.0
    d = sim.initial_state(np.array([STRAIGHT[j] for j in JOINTS]))
    k = JOINTS.index(joint)
    target = np.radians(np.array([STRAIGHT[j] for j in JOINTS]) - np.array([0, 180, 0, 180]))
    target[k] = np.radians(setpoint_deg - (180.0 if joint.endswith("knee") else 0.0))
    qa, da = sim.joint_qpos, sim.joint_dof
    speeds, torques = [], []
    for _ in range(int(seconds / m.opt.timestep)):
        tau, _ = servo_torques(target - d.qpos[qa], d.qvel[da], sim.stall, sim.no_load, sim.dead_zone, sim.full_drive, sim.rate)
        d.ctrl[:] = tau
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[da[k]] = load_nm
        mujoco.mj_step(m, d)
        speeds.append(d.qvel[da[k]])
        torques.append(tau[k])
    return np.array(speeds), np.array(torques)


@pytest.mark.parametrize("kind", ["hip", "knee"])
def test_a_free_servo_reaches_table01_no_load_speed(kind):
    joint = f"right_{kind}"
    setpoint = -80.0 if kind == "hip" else 90.0  # a long move: hip back, knee bent
    speeds, _ = stand_run(joint, setpoint, 0.0, 0.25)
    top = np.abs(speeds).max()
    assert 0.97 * NO_LOAD[kind] <= top <= NO_LOAD[kind] * (1 + 1e-6)


@pytest.mark.parametrize("kind", ["hip", "knee"])
def test_a_loaded_servo_follows_the_torque_speed_line_and_stalls_at_table01_torque(kind):
    joint = f"right_{kind}"
    setpoint = -80.0 if kind == "hip" else 90.0  # driving towards a smaller angle: negative torque, negative speed
    half, _ = stand_run(joint, setpoint, 0.5 * STALL[kind], 0.2)
    assert abs(half[-1]) == pytest.approx(0.5 * NO_LOAD[kind], rel=0.03)  # tau = tau_s (1 - w / w0)
    stalled, torque = stand_run(joint, setpoint, STALL[kind], 0.2)
    assert abs(stalled[-1]) < 0.01 * NO_LOAD[kind]
    assert abs(torque[-1]) == pytest.approx(STALL[kind], rel=1e-3)


def step_response(joint, step_deg, settings, seconds=0.2):
    """A servo on the stand (no gravity) stepped by `step_deg` from straight legs: time, angle change, mass-matrix J."""
    import mujoco

    sim = Simulator(GEO, SERVOS, settings)
    m = sim.model
    m.opt.gravity[:] = 0.0
    start = np.array([STRAIGHT[j] for j in JOINTS])
    d = sim.initial_state(start)
    k = JOINTS.index(joint)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    inertia = full[sim.joint_dof[k], sim.joint_dof[k]]  # the joint's own inertia (rotor included), the others held
    target = np.radians(start - np.array([0, 180, 0, 180]))
    target[k] += np.radians(step_deg)
    angle = []
    for _ in range(int(round(seconds / m.opt.timestep))):
        d.ctrl[:] = servo_torques(target - d.qpos[sim.joint_qpos], d.qvel[sim.joint_dof], sim.stall, sim.no_load,
                                  sim.dead_zone, sim.full_drive, sim.rate)[0]
        mujoco.mj_step(m, d)
        angle.append(d.qpos[sim.joint_qpos[k]])
    t = m.opt.timestep * np.arange(1, len(angle) + 1)
    return t, np.degrees(np.array(angle) - np.radians(start[k] - (180.0 if joint.endswith("knee") else 0.0))), inertia


def second_order_step(t, step, inertia, gain, damping):
    """x(t) of J x'' = K (step - x) - c x', x(0) = x'(0) = 0 (distinct roots of J r^2 + c r + K)."""
    r1, r2 = np.roots([inertia, damping, gain]).astype(complex)
    return (step * (1 - (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1))).real


@pytest.mark.parametrize("kind", ["hip", "knee"])
def test_servo_step_response_is_the_damped_loop_of_its_velocity_feedback(kind):
    # a 2 deg step stays in the loop's linear band (5 deg), no dead zone: J x'' = K e - (b + K T) x' with
    # K = tau_s / 5 deg, b = tau_s / w0 (back-EMF), T the velocity feedback chosen for damping ratio 1 unloaded:
    # with the reflected rotor inertia J_r = 10 ms x b, 2 sqrt(K J_r) = b + K T
    joint, step = f"right_{kind}", -2.0
    gain = STALL[kind] / math.radians(5.0)
    back_emf = STALL[kind] / NO_LOAD[kind]
    rotor = 0.01 * back_emf
    exact = dict(deadband_deg=0.0, gear_play_deg=0.0, mount="stand", timestep_s=0.0002)  # the continuous-time law
    t, x, inertia = step_response(joint, step, PhysicsSettings(**exact))
    assert inertia > rotor  # the servo case and the limb's mass add to the rotor
    damped = 2 * math.sqrt(gain * rotor)
    expected = second_order_step(t, step, inertia, gain, damped)
    assert np.abs(x - expected).max() < 0.03 * abs(step)
    overshoot = (x.min() - step) / step if step < 0 else (x.max() - step) / step
    zeta = damped / (2 * math.sqrt(gain * inertia))  # the loaded loop: below 1 by sqrt(J_r / J)
    assert overshoot == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), abs=0.01)
    assert overshoot < 0.05
    # back-EMF only (no velocity feedback): the loop of the first model rings
    t, x, _ = step_response(joint, step, PhysicsSettings(servo_damping_ratio=0.0, **exact))
    assert np.abs(x - second_order_step(t, step, inertia, gain, back_emf)).max() < 0.03 * abs(step)
    zeta0 = back_emf / (2 * math.sqrt(gain * inertia))
    ringing = (x.min() - step) / step
    assert ringing == pytest.approx(math.exp(-math.pi * zeta0 / math.sqrt(1 - zeta0**2)), abs=0.02)
    assert ringing > 0.2


def test_a_lifted_leg_swings_with_its_compound_pendulum_period():
    import mujoco

    sim = Simulator(GEO, SERVOS, PhysicsSettings(mount="stand"))
    m, d = sim.model, None
    d = sim.initial_state(np.array([0.0, 180.0, 4.0, 180.0]))  # right leg 4 deg forward, knee held straight
    qa, da = sim.joint_qpos, sim.joint_dof
    hold = np.radians([0.0, 0.0, 0.0, 0.0])
    hip = JOINTS.index("right_hip")
    angle = []
    for _ in range(3000):
        tau, _ = servo_torques(hold - d.qpos[qa], d.qvel[da], sim.stall, sim.no_load, sim.dead_zone, sim.full_drive, sim.rate)
        tau[hip] = 0.0  # hip servo unpowered, windings open: the leg swings on its bearing and gear train
        d.ctrl[:] = tau
        mujoco.mj_step(m, d)
        angle.append(d.qpos[qa[hip]])
    a = np.array(angle)
    ups = np.flatnonzero((a[:-1] < 0) & (a[1:] >= 0))
    period = np.mean(np.diff(ups)) * m.opt.timestep
    # compound pendulum about the hip: thigh servo 55 g at 17.5 mm, knee servo 31 g at 120 mm (each a 35 x 20 mm box),
    # plus the hip servo's reflected rotor inertia (time constant 10 ms x stall / no-load speed)
    box = (0.035**2 + 0.02**2) / 12
    inertia = 0.055 * (box + 0.0175**2) + 0.031 * (box + 0.120**2) + 0.01 * STALL["hip"] / NO_LOAD["hip"]
    moment = G * (0.055 * 0.0175 + 0.031 * 0.120)
    assert period == pytest.approx(2 * math.pi * math.sqrt(inertia / moment), rel=0.02)


def test_free_fall_on_the_pole_accelerates_by_its_weight_over_its_inertia():
    # lifted 3 cm, the robot falls on the pole: weight (robot + half the pole) over inertia (robot + a third of it)
    sim = Simulator(GEO, SERVOS, PhysicsSettings())
    cmd = Commands.constant(STRAIGHT, 0.06)
    d = sim.initial_state(cmd.angles_deg[0])
    import mujoco

    d.qpos[sim.elevation] = math.asin(0.03 / 1.0)
    mujoco.mj_forward(sim.model, d)
    z = []
    for _ in range(60):
        mujoco.mj_step(sim.model, d)
        z.append(d.site_xpos[sim.hip_site][2])
    t = sim.model.opt.timestep * np.arange(1, 61)
    acc = -2 * np.polyfit(t, np.array(z), 2)[0]
    assert acc == pytest.approx(G * (ROBOT_MASS + 0.2 / 2) / (ROBOT_MASS + 0.2 / 3), rel=0.02)
    assert sim.free_fall_m_s2 == pytest.approx(acc, rel=0.02)  # what the ballistic flight need falls at


def tipping_impulse(sim, d):
    """The smallest horizontal hip impulse that tips the standing robot over its stumps' front edge (rigid body)."""
    m = sim.model
    robot = [int(b) for b in sim.robot_bodies]
    toe = np.array([d.site_xpos[sim.soles[0]][0] + 0.015, 0.0, 0.0])  # the 30 mm stump's front edge
    lateral = np.array([0.0, 1.0, 0.0])
    hip = d.site_xpos[sim.hip_site]
    toe_line = np.array([toe[0], hip[1], 0.0])
    arm = hip - toe_line
    inertia = inertia_about(m, d, robot, toe_line, lateral) + (0.2 / 3) * (arm[0] ** 2 + arm[2] ** 2)
    weight = m.body_mass[robot] @ d.xipos[robot][:, [0, 2]] + (0.2 / 2) * hip[[0, 2]]
    mass_g = m.body_mass[robot].sum() + 0.2 / 2
    centre = weight / mass_g - toe_line[[0, 2]]
    barrier = mass_g * G * (np.hypot(*centre) - centre[1])
    return math.sqrt(2 * barrier * inertia) / arm[2]


def test_pitch_free_push_on_a_standing_robot_matches_the_support_limit():
    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free"))
    cmd = Commands.constant(STRAIGHT, 1.5)
    d = sim.initial_state(cmd.angles_deg[0])
    limit = tipping_impulse(sim, d)
    assert 0.005 < limit < 0.5  # a few hundredths of a newton-second: "any disturbance"
    calm = sim.run(cmd, disturbance=Disturbance(push_n_s=0.85 * limit, push_at_s=0.3, push_duration_s=0.01))
    tipped = sim.run(cmd, disturbance=Disturbance(push_n_s=1.2 * limit, push_at_s=0.3, push_duration_s=0.01))
    assert calm.fell_at_s is None and np.abs(calm.pitch_rad).max() < 0.2
    assert tipped.fell_at_s is not None


def test_clamp_friction_holds_the_pitch_against_a_smaller_torque():
    # pitch free with dry friction T in the clamp: the torso does not turn under a steady torque below T, it does above
    import mujoco

    for torque, turns in ((0.05, False), (0.2, True)):
        sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch="free", pitch_friction_nm=0.1, mount="pole"))
        m = sim.model
        m.opt.gravity[:] = 0.0
        d = sim.initial_state(np.array([STRAIGHT[j] for j in JOINTS]))
        d.qpos[sim.elevation] = 0.1  # in the air
        pitch = dof(m, "pitch")
        for _ in range(300):
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[pitch] = torque
            mujoco.mj_step(m, d)
        assert (abs(d.qpos[sim.pitch]) > 0.05) == turns


def test_energy_is_conserved_in_the_fall_and_lost_at_the_impact():
    # servos unpowered (no torque, no back-EMF): pole and robot fall 3 cm; MuJoCo's energy (potential + kinetic)
    # stays constant until the stumps hit the floor, the soft inelastic contact then only takes energy out
    import mujoco

    sim = Simulator(GEO, SERVOS, PhysicsSettings())
    m = sim.model
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    d = sim.initial_state(np.array([STRAIGHT[j] for j in JOINTS]))
    d.qpos[sim.elevation] = math.asin(0.03 / 1.0)
    mujoco.mj_forward(m, d)
    energy, touching = [], []
    for _ in range(400):
        mujoco.mj_step(m, d)
        energy.append(d.energy.sum())
        touching.append(d.ncon > 0)
    energy, touching = np.array(energy), np.array(touching)
    first = int(np.argmax(touching))
    assert 40 < first < 120  # the drop of 3 cm at ~11 m/s^2 takes ~74 ms
    # the semi-implicit integrator loses about M g^2 dt^2 / 2 per step in free fall: ~1 % of the drop by the impact
    per_step = (m.body_mass[sim.robot_bodies].sum() + 0.1) * G**2 * m.opt.timestep**2 / 2
    assert np.abs(energy[:first] - energy[0]).max() < 1.5 * per_step * first
    assert energy.max() <= energy[0] + 1e-9
    assert energy[-1] < energy[0] - 0.5 * (m.body_mass[sim.robot_bodies].sum() + 0.1) * G * 0.03
