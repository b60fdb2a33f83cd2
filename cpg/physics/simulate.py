"""Drive the MuJoCo RedBot with 20 ms joint commands and record what happens.

The servo model: each tick's command is the target; the position actuator's setpoint moves
towards it at most at the servo's no-load speed (table01: 60 deg in 0.10 s for the hips,
0.09 s for the knees), updated every physics step (`PhysicsSettings.slew_limit`), and the
actuator's force is clipped at the stall torque. Everything is recorded per physics step:
achieved vs commanded angles, actuator torques and whether they sit at the limit, which feet
touch the floor with what force, and the slip speed: the horizontal velocity of the foot's
material point at the contact (from the contact Jacobian), so a rolling foot does not slip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from cpg.errors import UserError
from cpg.robot import JOINTS, Geometry, Servo

from .model import PhysicsSettings, build_model

LEGS = ("left", "right")
#: the thesis' knee angle is 180 deg + the MuJoCo knee angle (0 = straight)
KNEE_OFFSET_DEG = 180.0


@dataclass
class Commands:
    """Joint commands (N, 4) in degrees (JOINTS order, RedBot conventions), one per tick of `tick_s`.

    Command k is applied from t0_s + k * tick_s for one tick.
    """

    angles_deg: np.ndarray
    tick_s: float
    t0_s: float = 0.0

    def __post_init__(self):
        a = np.asarray(self.angles_deg, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != len(JOINTS) or len(a) == 0:
            raise UserError(f"physics commands: expected (ticks, {len(JOINTS)}) angles in {JOINTS} order, got {a.shape}")
        if not np.isfinite(a).all():
            raise UserError("physics commands: angles contain NaN or infinite values")
        if not (np.isfinite(self.tick_s) and self.tick_s > 0):
            raise UserError(f"physics commands: tick must be a positive number of seconds, got {self.tick_s!r}")
        self.angles_deg = a

    @property
    def duration_s(self) -> float:
        return len(self.angles_deg) * self.tick_s

    def joint(self, name: str) -> np.ndarray:
        return self.angles_deg[:, JOINTS.index(name)]

    @classmethod
    def constant(cls, angles: Mapping[str, float], duration_s: float, tick_s: float = 0.02) -> "Commands":
        n = int(round(duration_s / tick_s))
        return cls(np.tile([float(angles[j]) for j in JOINTS], (n, 1)), tick_s)


@dataclass
class Trajectory:
    """Per physics step k (state after the step, t_s = t0 + (k + 1) dt); legs in LEGS order."""

    t_s: np.ndarray
    dt_s: float
    qpos: np.ndarray  # (S, nq)
    hip_xz: np.ndarray  # (S, 2)
    pitch_rad: np.ndarray  # (S,)
    joint_deg: np.ndarray  # (S, 4) achieved, RedBot conventions
    setpoint_deg: np.ndarray  # (S, 4) slew-limited setpoint
    command_deg: np.ndarray  # (S, 4) the tick's command
    torque_nm: np.ndarray  # (S, 4) actuator torque, + = towards a larger joint angle
    saturated: np.ndarray  # (S, 4) bool: the torque is at the servo's stall torque
    contact: np.ndarray  # (S, 2) bool
    normal_force_n: np.ndarray  # (S, 2)
    tangential_force_n: np.ndarray  # (S, 2)
    slip_speed_m_s: np.ndarray  # (S, 2) |v_x| of the foot's material point at its contact (0 off the ground)
    points_xz: np.ndarray  # (N, 2, 3, 2): per leg hip, knee, sole (x, z) at the end of every tick
    fell_at_s: float | None
    steps_per_tick: int


def _mujoco_angles(angles_deg: np.ndarray) -> np.ndarray:
    """RedBot degrees (JOINTS order) -> MuJoCo joint radians."""
    out = np.array(angles_deg, dtype=np.float64)
    knees = [JOINTS.index(j) for j in JOINTS if j.endswith("knee")]
    out[..., knees] -= KNEE_OFFSET_DEG
    return np.radians(out)


def _redbot_angles(q_rad: np.ndarray) -> np.ndarray:
    out = np.degrees(q_rad)
    knees = [JOINTS.index(j) for j in JOINTS if j.endswith("knee")]
    out[..., knees] += KNEE_OFFSET_DEG
    return out


def slew_limited_setpoints(targets: np.ndarray, start: np.ndarray, steps_per_tick: int,
                           max_step: np.ndarray | None) -> np.ndarray:
    """Per physics step, the servo setpoint: it moves towards the tick's target by at most `max_step` a step.

    The setpoint depends on the commands alone (a servo does not look at its load), so the
    whole series is computed before the simulation, one tick at a time.
    """
    n_ticks, n = targets.shape
    out = np.empty((n_ticks * steps_per_tick, n))
    if max_step is None:
        return np.repeat(targets, steps_per_tick, axis=0)
    ramp = np.arange(1, steps_per_tick + 1)[:, None] * max_step[None, :]
    current = np.asarray(start, dtype=np.float64).copy()
    for i in range(n_ticks):
        block = current + np.clip(targets[i] - current, -ramp, ramp)
        out[i * steps_per_tick:(i + 1) * steps_per_tick] = block
        current = block[-1]
    return out


def standing_height(angles_deg: np.ndarray, geo: Geometry, foot_radius_m: float) -> float:
    """Hip height at which the lower foot sphere just touches the floor for these joint angles."""
    lowest = []
    for leg in LEGS:
        hip = np.radians(angles_deg[JOINTS.index(f"{leg}_hip")])
        knee = angles_deg[JOINTS.index(f"{leg}_knee")]
        shin = hip - np.radians(180.0 - knee)
        centre_z = -geo.thigh_m * np.cos(hip) - (geo.shin_m - foot_radius_m) * np.cos(shin)
        lowest.append(centre_z - foot_radius_m)
    return float(-min(lowest))


class Simulator:
    """One compiled model and the ids the loop needs; `run` starts from a fresh state each call."""

    def __init__(self, geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings = PhysicsSettings(),
                 *, render_size: tuple[int, int] = (320, 240)):
        import mujoco

        self.mujoco = mujoco
        self.geo, self.servos, self.settings = geo, dict(servos), settings
        self.model = build_model(geo, servos, settings, render_size=render_size)
        m = self.model
        name = lambda kind, n: mujoco.mj_name2id(m, kind, n)  # noqa: E731
        self.joint_qpos = np.array([m.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in JOINTS])
        self.joint_dof = np.array([m.jnt_dofadr[name(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in JOINTS])
        self.boom = [m.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ("boom_x", "boom_z")]
        pitch = name(mujoco.mjtObj.mjOBJ_JOINT, "pitch")
        self.pitch = None if pitch < 0 else m.jnt_qposadr[pitch]
        self.foot_geoms = np.array([name(mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot") for leg in LEGS])
        self.foot_bodies = np.array([name(mujoco.mjtObj.mjOBJ_BODY, f"{leg}_shin") for leg in LEGS])
        self.hip_body = name(mujoco.mjtObj.mjOBJ_BODY, "hip")
        self.shin_bodies = self.foot_bodies
        self.soles = np.array([name(mujoco.mjtObj.mjOBJ_SITE, f"{leg}_sole") for leg in LEGS])
        self.thighs = np.array([name(mujoco.mjtObj.mjOBJ_BODY, f"{leg}_thigh") for leg in LEGS])
        self.limits = np.array([servos[j].max_torque_nm for j in JOINTS])
        self.speeds = np.array([servos[j].max_speed_rad_s for j in JOINTS])
        self.start_height = float(m.body_pos[self.hip_body][2])

    def initial_state(self, angles_deg: np.ndarray):
        """A fresh MjData with the joints at `angles_deg` and the lower foot touching the floor."""
        mujoco = self.mujoco
        d = mujoco.MjData(self.model)
        d.qpos[self.joint_qpos] = _mujoco_angles(angles_deg)
        d.qpos[self.boom[1]] = standing_height(angles_deg, self.geo, self.settings.foot_radius_m) + 2e-4 - self.start_height
        d.ctrl[:] = d.qpos[self.joint_qpos]
        mujoco.mj_forward(self.model, d)
        return d

    def points(self, qpos: np.ndarray) -> np.ndarray:
        """(N, 2, 3, 2): per leg hip, knee and sole (x, z) for each row of `qpos` (forward kinematics)."""
        mujoco, m = self.mujoco, self.model
        d = mujoco.MjData(m)
        out = np.empty((len(qpos), 2, 3, 2))
        for k, q in enumerate(qpos):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            for leg in range(2):
                out[k, leg, 0] = d.xpos[self.thighs[leg]][[0, 2]]
                out[k, leg, 1] = d.xpos[self.shin_bodies[leg]][[0, 2]]
                out[k, leg, 2] = d.site_xpos[self.soles[leg]][[0, 2]]
        return out

    def run(self, commands: Commands, *, fall_hip_height_m: float = 0.1, fall_pitch_rad: float = 1.0) -> Trajectory:
        mujoco, m = self.mujoco, self.model
        dt = float(m.opt.timestep)
        spt = commands.tick_s / dt
        if abs(spt - round(spt)) > 1e-9 or round(spt) < 1:
            raise UserError(f"physics: the servo tick {commands.tick_s!r} s is not a whole number of {dt!r} s steps")
        spt = int(round(spt))
        n_steps = len(commands.angles_deg) * spt
        d = self.initial_state(commands.angles_deg[0])
        max_step = self.speeds * dt if self.settings.slew_limit else None
        setpoints = slew_limited_setpoints(_mujoco_angles(commands.angles_deg), d.qpos[self.joint_qpos], spt, max_step)

        qpos = np.empty((n_steps, m.nq))
        torque = np.empty((n_steps, len(JOINTS)))
        contact = np.zeros((n_steps, 2), dtype=bool)
        normal = np.zeros((n_steps, 2))
        tangential = np.zeros((n_steps, 2))
        slip = np.zeros((n_steps, 2))
        force6 = np.zeros(6)
        jacp = np.zeros((3, m.nv))
        fell_at = None
        foot_of_geom = {int(g): k for k, g in enumerate(self.foot_geoms)}
        hip_z, pitch = self.boom[1], self.pitch
        low = fall_hip_height_m - self.start_height  # the boom_z coordinate of a fall
        for k in range(n_steps):
            d.ctrl[:] = setpoints[k]
            mujoco.mj_step(m, d)
            qpos[k] = d.qpos
            torque[k] = d.actuator_force
            if d.ncon:
                geoms = d.contact.geom
                for c in range(d.ncon):
                    foot = foot_of_geom.get(int(geoms[c, 0]), foot_of_geom.get(int(geoms[c, 1])))
                    if foot is None:
                        continue
                    mujoco.mj_contactForce(m, d, c, force6)
                    contact[k, foot] = True
                    normal[k, foot] += force6[0]
                    tangential[k, foot] += float(np.hypot(force6[1], force6[2]))
                    mujoco.mj_jac(m, d, jacp, None, d.contact.pos[c], int(self.foot_bodies[foot]))
                    slip[k, foot] = abs(float(jacp[0] @ d.qvel))
            if fell_at is None and (d.qpos[hip_z] < low or (pitch is not None and abs(d.qpos[pitch]) > fall_pitch_rad)):
                fell_at = commands.t0_s + (k + 1) * dt
        joint = _redbot_angles(qpos[:, self.joint_qpos])
        return Trajectory(
            t_s=commands.t0_s + dt * np.arange(1, n_steps + 1),
            dt_s=dt,
            qpos=qpos,
            hip_xz=np.stack([qpos[:, self.boom[0]], qpos[:, self.boom[1]] + self.start_height], axis=1),
            pitch_rad=qpos[:, self.pitch] if self.pitch is not None else np.zeros(n_steps),
            joint_deg=joint,
            setpoint_deg=_redbot_angles(setpoints),
            command_deg=np.repeat(commands.angles_deg, spt, axis=0),
            torque_nm=torque,
            saturated=np.abs(torque) >= self.limits * (1 - 1e-9),
            contact=contact,
            normal_force_n=normal,
            tangential_force_n=tangential,
            slip_speed_m_s=slip * contact,
            points_xz=self.points(qpos[spt - 1 :: spt]),
            fell_at_s=fell_at,
            steps_per_tick=spt,
        )
