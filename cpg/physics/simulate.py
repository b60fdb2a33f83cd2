"""Drive the MuJoCo RedBot with joint commands through hobby servos, and record what happens.

The servo (`servo_torques`), per 1 ms physics step: the position loop compares the setpoint
with the output shaft's angle (the potentiometer sits on it) and subtracts a velocity feedback
(the shaft speed x `PhysicsSettings.velocity_feedback_s`: a hobby servo's amplifier senses the
motor's back-EMF and brakes before the target); signals within the deadband plus half the gear
play give no drive (the motor's terminals shorted: back-EMF braking only); beyond, the drive
grows linearly and saturates at `full_drive_error_deg`; the motor gives tau = tau_stall (u - omega / omega_no_load) (a DC motor
at drive fraction u: table01's stall torque at standstill, no torque at the no-load speed), and
|tau| <= tau_stall. The setpoint is the command in effect at the start of each PWM frame
(`pwm_period_s`, 20 ms) and holds for the frame. Per step the driver records achieved vs
commanded angles, servo torques and drive saturation, which feet touch the floor with what
force, and the slip speed: the horizontal velocity, along the path, of the foot's material
point at the centroid of its contacts (contact Jacobian), so a foot rocking on its edge does
not count as slip.

Coordinates of a run: ``hip_xz`` is (distance along the path, hip height); the path is the
circle of the pole's length, so distance = L x yaw. Pushes and slopes (`Disturbance`) act as
forces along the path's tangent.

Why one module of about 430 lines (issue 25): the servo law, the PWM setpoints and the `Simulator`'s step
loop with its per-step records are one model (docs/physics.md); `cpg.physics.batch` reproduces this loop
bit for bit, and keeping it whole keeps the reference it is compared with in one place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from cpg.errors import UserError
from cpg.robot import GRAVITY_M_S2, JOINTS, Geometry, Servo

from .model import STAND_HEIGHT_M, PhysicsSettings, build_model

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


@dataclass(frozen=True)
class Disturbance:
    """External actions during a run: a horizontal push at the hip, a slope along the path.

    - push: `push_n_s` newton-seconds along the path's tangent (+ = forward) applied as a
      constant force on the torso for `push_duration_s` from `push_at_s` (the run's time axis);
    - slope: the floor rises by `slope_deg` along the path: the weight's component along the
      path (- m g sin) acts on every robot body and the normal part is m g cos (the floor's
      geometry stays level: the foot clearance change of a 5 deg slope is not modelled).
    """

    push_n_s: float = 0.0
    push_at_s: float = 0.0
    push_duration_s: float = 0.02
    slope_deg: float = 0.0


@dataclass
class Trajectory:
    """Per physics step k (state after the step, t_s = t0 + (k + 1) dt); legs in LEGS order."""

    t_s: np.ndarray
    dt_s: float
    qpos: np.ndarray  # (S, nq)
    hip_xz: np.ndarray  # (S, 2): distance along the path, hip height
    hip_world: np.ndarray  # (S, 3)
    heading_rad: np.ndarray  # (S,) the path's tangent direction (the pole's yaw)
    pitch_rad: np.ndarray  # (S,) torso pitch about the pole (0 when locked)
    joint_deg: np.ndarray  # (S, 4) achieved, RedBot conventions
    joint_speed_rad_s: np.ndarray  # (S, 4)
    setpoint_deg: np.ndarray  # (S, 4) the servo's setpoint (the command sampled at each PWM frame)
    command_deg: np.ndarray  # (S, 4) the tick's command
    torque_nm: np.ndarray  # (S, 4) servo torque, + = towards a larger joint angle
    saturated: np.ndarray  # (S, 4) bool: the drive is at full (the torque is on the torque-speed line)
    contact: np.ndarray  # (S, 2) bool
    normal_force_n: np.ndarray  # (S, 2)
    tangential_force_n: np.ndarray  # (S, 2)
    slip_speed_m_s: np.ndarray  # (S, 2) |v| along the path of the foot's material point at its contacts (0 off the ground)
    points_xz: np.ndarray  # (N, 2, 3, 2): per leg hip, knee, sole (path distance, height) at the end of every tick
    fell_at_s: float | None
    steps_per_tick: int
    weight_n: float = 0.0  # what the feet carry standing still: the robot's weight plus the pole's share
    free_fall_m_s2: float = GRAVITY_M_S2  # the hips' acceleration in free fall (on the pole: weight over inertia)
    extra: dict = field(default_factory=dict)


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


def pwm_setpoints(targets: np.ndarray, steps_per_tick: int, steps_per_frame: int) -> np.ndarray:
    """Per physics step, the servo setpoint: the command in effect when the step's PWM frame began.

    A frame of the period the commands tick (or a divisor of it) passes every command on; a
    longer frame (the dsPIC's 40 ms) drops the commands that fall inside a frame.
    """
    n_steps = len(targets) * steps_per_tick
    frame_start = (np.arange(n_steps) // steps_per_frame) * steps_per_frame
    return targets[frame_start // steps_per_tick]


def servo_torques(error_rad: np.ndarray, speed_rad_s: np.ndarray, stall_nm: np.ndarray, no_load_rad_s: np.ndarray,
                  dead_zone_rad: float, full_drive_rad: float, rate_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The hobby servo's output torque and its drive fraction u in [-1, 1] (see the module docstring).

    The error amplifier's signal is the position error less `rate_s` x the shaft speed (the servo's velocity
    feedback, sensed from the motor's back-EMF); the dead zone and the saturation act on that signal.
    """
    s = error_rad - rate_s * speed_rad_s
    u = np.abs(s) - dead_zone_rad
    np.maximum(u, 0.0, out=u)
    u *= np.sign(s) / (full_drive_rad - dead_zone_rad)
    np.minimum(u, 1.0, out=u)
    np.maximum(u, -1.0, out=u)
    tau = u - speed_rad_s / no_load_rad_s
    tau *= stall_nm
    np.minimum(tau, stall_nm, out=tau)
    np.maximum(tau, -stall_nm, out=tau)
    return tau, u


def standing_height(angles_deg: np.ndarray, geo: Geometry, foot_length_m: float) -> float:
    """Hip height at which the lowest corner of the lower stump just touches the floor for these joint angles."""
    lowest = []
    for leg in LEGS:
        hip = np.radians(angles_deg[JOINTS.index(f"{leg}_hip")])
        knee = angles_deg[JOINTS.index(f"{leg}_knee")]
        shin = hip - np.radians(180.0 - knee)
        sole_z = -geo.thigh_m * np.cos(hip) - geo.shin_m * np.cos(shin)
        lowest.append(sole_z - 0.5 * foot_length_m * abs(np.sin(shin)))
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
        self._id = lambda kind, n: mujoco.mj_name2id(m, kind, n)  # noqa: E731
        jid = lambda n: self._id(mujoco.mjtObj.mjOBJ_JOINT, n)  # noqa: E731
        self.joint_qpos = np.array([m.jnt_qposadr[jid(j)] for j in JOINTS])
        self.joint_dof = np.array([m.jnt_dofadr[jid(j)] for j in JOINTS])
        # the four joints are consecutive in the generated model: slices are views (the step loop's hot path)
        for name in ("joint_qpos", "joint_dof"):
            adr = getattr(self, name)
            if np.array_equal(adr, np.arange(adr[0], adr[0] + len(JOINTS))):
                setattr(self, name + "_slice", slice(int(adr[0]), int(adr[0]) + len(JOINTS)))
            else:
                setattr(self, name + "_slice", adr)
        self.on_pole = settings.mount == "pole"
        self.yaw = m.jnt_qposadr[jid("pole_yaw")] if self.on_pole else None
        self.elevation = m.jnt_qposadr[jid("pole_elevation")] if self.on_pole else None
        pitch = jid("pitch")
        self.pitch = None if pitch < 0 else m.jnt_qposadr[pitch]
        self.foot_geoms = np.array([self._id(mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot") for leg in LEGS])
        self.shin_bodies = np.array([self._id(mujoco.mjtObj.mjOBJ_BODY, f"{leg}_shin") for leg in LEGS])
        self.thighs = np.array([self._id(mujoco.mjtObj.mjOBJ_BODY, f"{leg}_thigh") for leg in LEGS])
        self.soles = np.array([self._id(mujoco.mjtObj.mjOBJ_SITE, f"{leg}_sole") for leg in LEGS])
        self.torso = self._id(mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.hip_site = self._id(mujoco.mjtObj.mjOBJ_SITE, "hip")
        self.stall = np.array([servos[j].max_torque_nm for j in JOINTS])
        self.no_load = np.array([servos[j].max_speed_rad_s for j in JOINTS])
        self.dead_zone = np.radians(settings.deadband_deg + settings.gear_play_deg / 2)
        self.full_drive = np.radians(settings.full_drive_error_deg)
        self.rate = np.array([settings.velocity_feedback_s(servos[j]) for j in JOINTS])
        self.robot_bodies = np.array([b for b in range(m.nbody) if self._descends_from(b, self.torso)])
        robot_mass = float(m.body_mass[self.robot_bodies].sum())
        self.weight_n = GRAVITY_M_S2 * (robot_mass + (settings.pole_mass_kg / 2 if self.on_pole else 0.0))
        # the rod's weight acts at half its length, its inertia is a third of its mass at the hips: g (m + m_p/2) / (m + m_p/3)
        self.free_fall_m_s2 = (GRAVITY_M_S2 * (robot_mass + settings.pole_mass_kg / 2) / (robot_mass + settings.pole_mass_kg / 3)
                               if self.on_pole else GRAVITY_M_S2)

    def _descends_from(self, body: int, root: int) -> bool:
        while body > 0:
            if body == root:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def initial_state(self, angles_deg: np.ndarray):
        """A fresh MjData with the joints at `angles_deg` and the lower stump's lowest corner 0.2 mm above the floor."""
        mujoco = self.mujoco
        d = mujoco.MjData(self.model)
        d.qpos[self.joint_qpos] = _mujoco_angles(angles_deg)
        if self.on_pole:
            pivot_z = self.geo.thigh_m + self.geo.shin_m
            target = standing_height(angles_deg, self.geo, self.settings.foot_length_m) + 2e-4
            d.qpos[self.elevation] = np.arcsin(np.clip((target - pivot_z) / self.settings.pole_length_m, -1, 1))
        mujoco.mj_forward(self.model, d)
        return d

    def hip_state(self, d) -> tuple[float, float]:
        """(distance along the path, hip height) of a state."""
        if not self.on_pole:
            return 0.0, STAND_HEIGHT_M
        return float(self.settings.pole_length_m * d.qpos[self.yaw]), float(d.site_xpos[self.hip_site][2])

    def points(self, qpos: np.ndarray) -> np.ndarray:
        """(N, 2, 3, 2): per leg hip, knee and sole (path distance, height) for each row of `qpos`."""
        mujoco, m = self.mujoco, self.model
        d = mujoco.MjData(m)
        out = np.empty((len(qpos), 2, 3, 2))
        for k, q in enumerate(qpos):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            s, _ = self.hip_state(d)
            hip = d.site_xpos[self.hip_site]
            yaw = q[self.yaw] if self.on_pole else 0.0
            tangent = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            for leg in range(2):
                for p, pos in enumerate((d.xpos[self.thighs[leg]], d.xpos[self.shin_bodies[leg]], d.site_xpos[self.soles[leg]])):
                    out[k, leg, p] = (s + float((pos - hip) @ tangent), pos[2])
        return out

    def run(self, commands: Commands, *, fall_hip_height_m: float = 0.1, fall_pitch_rad: float = 1.0,
            disturbance: Disturbance | None = None, stop_after_fall_s: float | None = None,
            on_tick: Callable[[int, object], np.ndarray] | None = None) -> Trajectory:
        """Simulate the commands; `stop_after_fall_s` ends the run that long after a fall (the disturbance scenarios).

        `on_tick(tick, d) -> (4,) degrees` (the closed loop, `cpg.physics.closed_loop`): before each tick k >= 1 the
        callback gets the state after tick k - 1's last step (read it, do not change it) and returns command k, which
        is written into `commands.angles_deg[k]` and drives the servos for the tick through the same PWM frames as a
        given command; command 0 (the start pose) is the given one; rows after an early stop are not filled.
        """
        mujoco, m = self.mujoco, self.model
        dt = float(m.opt.timestep)
        spt = commands.tick_s / dt
        if abs(spt - round(spt)) > 1e-9 or round(spt) < 1:
            raise UserError(f"physics: the servo tick {commands.tick_s!r} s is not a whole number of {dt!r} s steps")
        spt = int(round(spt))
        spf = int(round(self.settings.pwm_period_s / dt))
        n_steps = len(commands.angles_deg) * spt
        d = self.initial_state(commands.angles_deg[0])
        if on_tick is None:
            setpoints = pwm_setpoints(_mujoco_angles(commands.angles_deg), spt, spf)
        else:  # filled tick by tick: per step, the tick whose command is in effect when the step's PWM frame began
            targets = _mujoco_angles(commands.angles_deg)
            source = pwm_setpoints(np.arange(len(targets)), spt, spf)
            setpoints = np.empty((n_steps, len(JOINTS)))
            setpoints[:spt] = targets[source[:spt]]

        qpos = np.empty((n_steps, m.nq))
        qvel = np.empty((n_steps, len(JOINTS)))
        torque = np.empty((n_steps, len(JOINTS)))
        drive = np.empty((n_steps, len(JOINTS)))
        hip_world = np.empty((n_steps, 3))
        contact = np.zeros((n_steps, 2), dtype=bool)
        normal = np.zeros((n_steps, 2))
        tangential = np.zeros((n_steps, 2))
        slip = np.zeros((n_steps, 2))
        force6 = np.zeros(6)
        jacp = np.zeros((3, m.nv))
        fell_at = None
        foot_of_geom = {int(g): k for k, g in enumerate(self.foot_geoms)}
        jq, jd = self.joint_qpos_slice, self.joint_dof_slice
        stall, no_load, dz, full, rate = self.stall, self.no_load, self.dead_zone, self.full_drive, self.rate
        shins = [int(b) for b in self.shin_bodies]
        zeros3 = np.zeros(3)
        push = self._push_schedule(disturbance, commands.t0_s, dt, n_steps)
        slope = self._slope_forces(disturbance)
        yaw_adr, pitch, hip_site = self.yaw, self.pitch, self.hip_site
        end = n_steps
        for k in range(n_steps):
            if on_tick is not None and k and k % spt == 0:
                tick = k // spt
                row = np.asarray(on_tick(tick, d), dtype=np.float64)
                if row.shape != (len(JOINTS),) or not np.isfinite(row).all():
                    raise UserError(f"physics: the controller's command {tick} must be {len(JOINTS)} finite angles, got {row!r}")
                commands.angles_deg[tick] = row
                targets[tick] = _mujoco_angles(row)
                setpoints[k:k + spt] = targets[source[k:k + spt]]
            tau, u = servo_torques(setpoints[k] - d.qpos[jq], d.qvel[jd], stall, no_load, dz, full, rate)
            d.ctrl[:] = tau
            if slope is not None or push is not None:
                self._apply_external(d, slope, push[k] if push is not None else 0.0)
            mujoco.mj_step(m, d)
            qpos[k] = d.qpos
            qvel[k] = d.qvel[jd]
            torque[k] = tau
            drive[k] = u
            hip = d.site_xpos[hip_site]
            hip_world[k] = hip
            ncon = d.ncon
            if ncon:
                cons = d.contact
                geoms, positions = cons.geom, cons.pos
                centroid = [zeros3, zeros3]
                count = [0, 0]
                for c in range(ncon):
                    foot = foot_of_geom.get(int(geoms[c, 0]), foot_of_geom.get(int(geoms[c, 1])))
                    if foot is None:
                        continue
                    mujoco.mj_contactForce(m, d, c, force6)
                    contact[k, foot] = True
                    normal[k, foot] += force6[0]
                    tangential[k, foot] += math.hypot(force6[1], force6[2])
                    centroid[foot] = centroid[foot] + positions[c]
                    count[foot] += 1
                if count[0] or count[1]:
                    yaw = d.qpos[yaw_adr] if yaw_adr is not None else 0.0
                    tx, ty = math.cos(yaw), math.sin(yaw)
                    for foot in (0, 1):
                        if count[foot]:
                            mujoco.mj_jac(m, d, jacp, None, centroid[foot] / count[foot], shins[foot])
                            v = jacp[:2] @ d.qvel
                            slip[k, foot] = abs(v[0] * tx + v[1] * ty)
            if fell_at is None and (hip[2] < fall_hip_height_m
                                    or (pitch is not None and abs(d.qpos[pitch]) > fall_pitch_rad)):
                fell_at = commands.t0_s + (k + 1) * dt
                if stop_after_fall_s is not None:
                    end = min(n_steps, k + 1 + int(round(stop_after_fall_s / dt)))
            if k + 1 >= end:
                break
        n = n_steps if end >= n_steps else max(spt, (end // spt) * spt)  # whole ticks
        sl = slice(0, n)
        joint = _redbot_angles(qpos[sl][:, jq])
        L = self.settings.pole_length_m
        heading = qpos[sl, yaw_adr] if yaw_adr is not None else np.zeros(n)
        hip_xz = np.stack([L * heading if yaw_adr is not None else np.zeros(n), hip_world[sl, 2]], axis=1)
        return Trajectory(
            t_s=commands.t0_s + dt * np.arange(1, n + 1),
            dt_s=dt,
            qpos=qpos[sl],
            hip_xz=hip_xz,
            hip_world=hip_world[sl],
            heading_rad=heading,
            pitch_rad=qpos[sl, pitch] if pitch is not None else np.zeros(n),
            joint_deg=joint,
            joint_speed_rad_s=qvel[sl],
            setpoint_deg=_redbot_angles(setpoints[sl]),
            command_deg=np.repeat(commands.angles_deg, spt, axis=0)[sl],
            torque_nm=torque[sl],
            saturated=np.abs(drive[sl]) >= 1.0,
            contact=contact[sl],
            normal_force_n=normal[sl],
            tangential_force_n=tangential[sl],
            slip_speed_m_s=slip[sl] * contact[sl],
            points_xz=self.points(qpos[spt - 1 : n : spt]),
            fell_at_s=fell_at,
            steps_per_tick=spt,
            weight_n=self.weight_n,
            free_fall_m_s2=self.free_fall_m_s2,
        )

    # external actions ---------------------------------------------------------------------------------------------
    def _push_schedule(self, dist: Disturbance | None, t0: float, dt: float, n_steps: int) -> np.ndarray | None:
        if dist is None or dist.push_n_s == 0.0:
            return None
        if dist.push_duration_s <= 0:
            raise UserError(f"physics disturbance: push_duration_s must be > 0, got {dist.push_duration_s!r}")
        t = t0 + dt * np.arange(n_steps)  # the step's start time
        on = (t >= dist.push_at_s - 1e-12) & (t < dist.push_at_s + dist.push_duration_s - 1e-12)
        steps = int(on.sum())
        return np.where(on, dist.push_n_s / (steps * dt) if steps else 0.0, 0.0)

    def _slope_forces(self, dist: Disturbance | None) -> np.ndarray | None:
        """Per robot body, the weight's component along the path (N) for the slope; gravity's normal part is set on the model."""
        if dist is None or dist.slope_deg == 0.0:
            self.model.opt.gravity[:] = (0.0, 0.0, -GRAVITY_M_S2)
            return None
        if not self.on_pole:
            raise UserError("physics disturbance: a slope needs the robot on its pole (mount: pole)")
        a = np.radians(dist.slope_deg)
        self.model.opt.gravity[:] = (0.0, 0.0, -GRAVITY_M_S2 * np.cos(a))
        return -GRAVITY_M_S2 * np.sin(a) * self.model.body_mass[self.robot_bodies]

    def _apply_external(self, d, slope: np.ndarray | None, push_n: float) -> None:
        yaw = d.qpos[self.yaw] if self.on_pole else 0.0
        tangent = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        d.xfrc_applied[:] = 0.0
        if slope is not None:
            d.xfrc_applied[self.robot_bodies, :3] = slope[:, None] * tangent[None, :]  # MuJoCo applies it at each centre of mass
        if push_n:  # at the hip axis: the force at the torso's centre of mass plus its moment about the hip
            force = push_n * tangent
            d.xfrc_applied[self.torso, :3] += force
            d.xfrc_applied[self.torso, 3:] += np.cross(d.site_xpos[self.hip_site] - d.xipos[self.torso], force)
