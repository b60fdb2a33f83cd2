"""A MuJoCo model of the RedBot on its pole, generated from the thesis' tables plus stated assumptions.

The robot numbers come from `cpg.robot.Geometry` (redbot_geometry.csv: segment lengths, the
servos' point masses and offsets, the 80 mm hip section) and `cpg.robot.Servo` (table01:
stall torque, no-load speed, mass); everything the thesis does not give is a field of
`PhysicsSettings` (config section ``physics.model``), each with its reason in docs/physics.md.

Bodies (x forward along the path, z up, the legs hinge about -y so a positive MuJoCo joint
angle is the thesis' positive direction; knee joint = thesis knee - 180 deg):

- the pole (boom): a uniform rod of `pole_length_m` and `pole_mass_kg` pivoting at its far
  end on two hinges, yaw about the vertical (forward travel: the robot walks on a circle of
  radius L) and elevation (the hips' vertical motion), so its inertia and weight act on the
  robot through the hip attachment instead of a lumped mass;
- the torso (the supporting hip section, thesis chapter 5: 80 mm tall above the hip axis) as
  a box of `torso_mass_kg`, `torso_depth_m` deep and `torso_width_m` wide, attached to the
  pole's end at the hip axis: welded (``pitch: locked``, the pole holds the hips' pitch) or on
  a hinge about the pole's long axis (``pitch: free``: the thesis' "still allowing it to fall
  over in the sagittal plane");
- per leg a thigh carrying the hip servo (S9402) and a shin carrying the knee servo (S9602),
  each servo a uniform box of table01's mass, `servo_case_m` in size, centred at the geometry
  table's point-mass offset along the limb (17.5 / 20 mm: half a servo's height), so the limbs
  have the inertia of a servo case rather than of a point;
- stump feet: a box `foot_length_m` x `foot_width_m` x `foot_height_m` at the end of each shin
  (the sole 100 mm below the knee, so a straight leg stays 200 mm long); only the feet touch
  the floor.

The servos are `<motor>` actuators: the driver (`cpg.physics.simulate`) computes each one's
torque from the hobby-servo law (position loop with the back-EMF velocity feedback, deadband and gear
play, torque-speed line).
The ``mount: stand`` variant welds the torso 0.5 m above the floor (a test stand for the servo
and pendulum checks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

from cpg.errors import UserError
from cpg.robot import JOINTS, Geometry, Servo

LEG_SPACING_M = 0.03  # lateral offset of each leg's plane from the torso's centre (only drawn and for the stumps' width)
STAND_HEIGHT_M = 0.5  # hip axis height on the test stand


def box_inertia(mass: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    """Principal moments of a uniform box with full side lengths sx, sy, sz."""
    return (mass * (sy**2 + sz**2) / 12.0, mass * (sx**2 + sz**2) / 12.0, mass * (sx**2 + sy**2) / 12.0)


@dataclass(frozen=True)
class PhysicsSettings:
    """What the thesis' tables do not give: contact, servo controller, torso, pole, feet (docs/physics.md)."""

    friction: float = 0.5
    pitch: str = "locked"  # "locked" (the pole holds it) or "free" (a hinge about the pole's long axis)
    pitch_friction_nm: float = 0.0  # pitch free: dry friction of the pole's clamp (0 = a frictionless hinge)
    mount: str = "pole"  # "pole" (the robot on its boom) or "stand" (torso welded in the air: tests)
    timestep_s: float = 0.001
    integrator: str = "implicitfast"
    contact_timeconst_s: float = 0.02
    contact_dampratio: float = 1.0
    # the pole
    pole_length_m: float = 1.0
    pole_mass_kg: float = 0.2
    # the torso (hip section); its height is the geometry table's 80 mm
    torso_mass_kg: float = 0.04
    torso_depth_m: float = 0.04
    torso_width_m: float = 0.06
    # servo cases (along the limb, sagittal, lateral) and stump feet
    servo_case_m: tuple = (0.035, 0.02, 0.04)
    foot_length_m: float = 0.03
    foot_width_m: float = 0.02
    foot_height_m: float = 0.01
    # the hobby servo
    full_drive_error_deg: float = 5.0  # position error at which the drive saturates (the loop's proportional band)
    deadband_deg: float = 0.1  # |error| below this is ignored
    gear_play_deg: float = 0.5  # total backlash at the output (modelled as +- half of it of free travel)
    motor_time_constant_s: float = 0.01  # mechanical time constant: sets the reflected rotor inertia (armature)
    servo_damping_ratio: float = 1.0  # the unloaded servo's position loop (velocity feedback sets it; 1 = no overshoot)
    pwm_period_s: float = 0.02  # the setpoint is refreshed this often (the 20 ms PWM frame)
    hip_range_deg: tuple = (-90.0, 90.0)  # mechanical stops (thesis hip angle)
    knee_range_deg: tuple = (60.0, 180.0)  # the knee cannot bend past straight (180)
    payload_kg: float = 0.0  # extra mass at the hip axis (disturbance scenarios)
    step_down_m: float = 0.0  # a step down of this height ahead of the robot (disturbance scenarios)
    step_at_m: float = 0.5  # where the step is, along the path from the start (m)
    supply_v: float = 6.0

    def __post_init__(self):
        if self.pitch not in ("locked", "free"):
            raise UserError(f"physics.model.pitch must be 'locked' or 'free', got {self.pitch!r}")
        if self.mount not in ("pole", "stand"):
            raise UserError(f"physics.model.mount must be 'pole' or 'stand', got {self.mount!r}")
        if self.integrator not in ("Euler", "RK4", "implicit", "implicitfast"):
            raise UserError(f"physics.model.integrator must be Euler, RK4, implicit or implicitfast, got {self.integrator!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type == "float" and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                          and math.isfinite(value) and value >= 0):
                raise UserError(f"physics.model.{f.name} must be a finite number >= 0, got {value!r}")
        for name in ("hip_range_deg", "knee_range_deg"):
            pair = getattr(self, name)
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError):
                raise UserError(f"physics.model.{name} must be [low, high], got {pair!r}") from None
            if not lo < hi:
                raise UserError(f"physics.model.{name} must be [low, high] with low < high, got {pair!r}")
            object.__setattr__(self, name, (lo, hi))
        if self.knee_range_deg[1] > 180.0:
            raise UserError(f"physics.model.knee_range_deg may not pass 180 (straight), got {self.knee_range_deg!r}")
        try:
            case = tuple(float(v) for v in self.servo_case_m)
        except (TypeError, ValueError):
            case = ()
        if len(case) != 3 or not all(math.isfinite(v) and v > 0 for v in case):
            raise UserError(f"physics.model.servo_case_m must be three positive lengths, got {self.servo_case_m!r}")
        object.__setattr__(self, "servo_case_m", case)
        for name in ("timestep_s", "contact_timeconst_s", "contact_dampratio", "friction", "pole_length_m",
                     "pole_mass_kg", "torso_mass_kg", "torso_depth_m", "torso_width_m", "foot_length_m",
                     "foot_width_m", "foot_height_m", "full_drive_error_deg", "motor_time_constant_s", "pwm_period_s"):
            if getattr(self, name) <= 0:
                raise UserError(f"physics.model.{name} must be > 0, got {getattr(self, name)!r}")
        if self.foot_height_m >= 0.05:
            raise UserError(f"physics.model.foot_height_m must be below 0.05 m (the stump sits in the shin), got {self.foot_height_m!r}")
        if self.deadband_deg + self.gear_play_deg / 2 >= self.full_drive_error_deg:
            raise UserError("physics.model.gear_play_deg must keep deadband_deg + gear_play_deg / 2 below "
                            f"full_drive_error_deg ({self.deadband_deg!r} + {self.gear_play_deg!r} / 2 >= "
                            f"{self.full_drive_error_deg!r})")
        steps = self.pwm_period_s / self.timestep_s
        if abs(steps - round(steps)) > 1e-9:
            raise UserError(f"physics.model.pwm_period_s {self.pwm_period_s!r} is not a whole number of "
                            f"timestep_s {self.timestep_s!r} steps")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "PhysicsSettings":
        """The settings of a ``physics.model`` mapping; an unknown key is a UserError naming it."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(cfg) - names)
        if unknown:
            raise UserError(f"physics.model: unknown key(s) {', '.join(unknown)}")
        return cls(**dict(cfg))

    def armature_kg_m2(self, servo: Servo) -> float:
        """Reflected rotor inertia: J = time constant x stall torque / no-load speed (gear-ratio invariant)."""
        return self.motor_time_constant_s * servo.max_torque_nm / servo.max_speed_rad_s

    def velocity_feedback_s(self, servo: Servo) -> float:
        """The servo's velocity feedback (s of error per rad/s) that gives its unloaded loop `servo_damping_ratio`.

        Linear region: J w' = K e - (b + K T) w with J the reflected rotor inertia, K = tau_stall / (full-drive
        error - dead zone) the loop's gain and b = tau_stall / w0 the motor's back-EMF damping; the damping
        ratio (b + K T) / (2 sqrt(K J)) is `servo_damping_ratio` for T = 2 zeta sqrt(J / K) - b / K (never < 0:
        the back-EMF alone already damps the loop to sqrt(e / (4 w0 t_m))).
        """
        band = math.radians(self.full_drive_error_deg - self.deadband_deg - self.gear_play_deg / 2)
        j_over_k = self.motor_time_constant_s * band / servo.max_speed_rad_s  # J / K = t_m (tau_s / w0) / (tau_s / band)
        return max(0.0, 2.0 * self.servo_damping_ratio * math.sqrt(j_over_k) - band / servo.max_speed_rad_s)

    def pole_inertia_about_pivot_kg_m2(self) -> float:
        """A uniform rod about its end: m L^2 / 3."""
        return self.pole_mass_kg * self.pole_length_m**2 / 3.0

    def torso_pitch_inertia_kg_m2(self, geo: Geometry) -> float:
        """The torso box about the hip axis (its centre half the hip section's height above it)."""
        h = geo.hip_section_m
        iyy = box_inertia(self.torso_mass_kg, self.torso_depth_m, self.torso_width_m, h)[1]
        return iyy + self.torso_mass_kg * (h / 2) ** 2


def _inertial(pos: tuple[float, float, float], mass: float, diag: tuple[float, float, float]) -> str:
    return (f'<inertial pos="{pos[0]:.6g} {pos[1]:.6g} {pos[2]:.6g}" mass="{mass:.6g}" '
            f'diaginertia="{diag[0]:.6g} {diag[1]:.6g} {diag[2]:.6g}"/>')


def _servo_inertial(offset_m: float, servo: Servo, case: tuple[float, float, float]) -> str:
    along, sagittal, lateral = case
    return _inertial((0.0, 0.0, -offset_m), servo.mass_kg, box_inertia(servo.mass_kg, sagittal, lateral, along))


def _leg(side: str, y: float, geo: Geometry, servos: Mapping[str, Servo], s: PhysicsSettings, rgba: str) -> str:
    l1, l2 = geo.thigh_m, geo.shin_m
    hip_lo, hip_hi = s.hip_range_deg
    knee_lo, knee_hi = s.knee_range_deg
    fl, fw, fh = s.foot_length_m, s.foot_width_m, s.foot_height_m
    arm = lambda j: s.armature_kg_m2(servos[j])  # noqa: E731
    return f"""
      <body name="{side}_thigh" pos="0 {y:.6g} 0">
        <joint name="{side}_hip" type="hinge" axis="0 -1 0" armature="{arm(f'{side}_hip'):.6g}"
               limited="true" range="{math.radians(hip_lo):.6g} {math.radians(hip_hi):.6g}"/>
        {_servo_inertial(geo.thigh_mass_offset_m, servos[f'{side}_hip'], s.servo_case_m)}
        <geom name="{side}_thigh" type="capsule" fromto="0 0 0 0 0 {-l1:.6g}" size="0.006" rgba="{rgba}" contype="0" conaffinity="0"/>
        <body name="{side}_shin" pos="0 0 {-l1:.6g}">
          <joint name="{side}_knee" type="hinge" axis="0 -1 0" armature="{arm(f'{side}_knee'):.6g}"
                 limited="true" range="{math.radians(knee_lo - 180.0):.6g} {math.radians(knee_hi - 180.0):.6g}"/>
          {_servo_inertial(geo.shin_mass_offset_m, servos[f'{side}_knee'], s.servo_case_m)}
          <geom name="{side}_shin" type="capsule" fromto="0 0 0 0 0 {-(l2 - fh):.6g}" size="0.005" rgba="{rgba}" contype="0" conaffinity="0"/>
          <geom name="{side}_foot" type="box" pos="0 0 {-(l2 - fh / 2):.6g}" size="{fl / 2:.6g} {fw / 2:.6g} {fh / 2:.6g}"
                rgba="{rgba}" mass="0" contype="0" conaffinity="1" condim="3" friction="{s.friction:.6g} 0.005 0.0001"/>
          <site name="{side}_sole" pos="0 0 {-l2:.6g}" size="0.003"/>
        </body>
      </body>"""


def _robot(geo: Geometry, servos: Mapping[str, Servo], s: PhysicsSettings, pos: str, joints: str) -> str:
    h = geo.hip_section_m
    torso = box_inertia(s.torso_mass_kg, s.torso_depth_m, s.torso_width_m, h)
    payload = ""
    if s.payload_kg > 0:  # a compact load at the hip axis (a 3 cm cube)
        payload = f"""<body name="payload">{_inertial((0, 0, 0), s.payload_kg, box_inertia(s.payload_kg, 0.03, 0.03, 0.03))}</body>"""
    return f"""<body name="torso" pos="{pos}">
      {joints}
      {_inertial((0.0, 0.0, h / 2), s.torso_mass_kg, torso)}
      <geom name="torso" type="box" size="{s.torso_depth_m / 2:.6g} {s.torso_width_m / 2:.6g} {h / 2:.6g}" pos="0 0 {h / 2:.6g}"
            rgba=".5 .5 .55 1" mass="0" contype="0" conaffinity="0"/>
      <site name="hip" pos="0 0 0" size="0.004"/>
      {payload}
      {_leg("left", -LEG_SPACING_M, geo, servos, s, ".12 .47 .71 1")}
      {_leg("right", LEG_SPACING_M, geo, servos, s, ".84 .15 .16 1")}
    </body>"""


def _floor(s: PhysicsSettings) -> str:
    """The floor; with a step down, the upper level is a box ending on the radial line at `step_at_m` of path."""
    fr = f'friction="{s.friction:.6g} 0.005 0.0001"'
    if s.step_down_m <= 0:
        return f'<geom name="floor" type="plane" size="4 4 0.05" material="grid" contype="1" conaffinity="0" {fr}/>'
    L = s.pole_length_m
    yaw = s.step_at_m / L  # the step's radial line, as an angle about the pivot at (0, L)
    size = 4.0
    tx, ty = math.cos(yaw), math.sin(yaw)  # the path's tangent at the step (forward)
    px, py = L * math.sin(yaw), L - L * math.cos(yaw)  # the path's point at the step
    cx, cy = px - tx * size, py - ty * size  # the upper level's box ends on the step's line (its +x face)
    return (f'<geom name="floor" type="plane" size="4 4 0.05" pos="0 0 {-s.step_down_m:.6g}" material="grid" '
            f'contype="1" conaffinity="0" {fr}/>\n'
            f'    <geom name="floor_upper" type="box" size="{size:.6g} {size:.6g} 0.05" pos="{cx:.6g} {cy:.6g} -0.05" '
            f'euler="0 0 {yaw:.6g}" rgba=".8 .8 .75 1" contype="1" conaffinity="0" {fr}/>')


def build_mjcf(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings = PhysicsSettings(), *,
               hip_height_m: float | None = None, render_size: tuple[int, int] = (320, 240)) -> str:
    """The MJCF text of the model; the pole's pivot sits at the standing hip height (legs straight) unless given."""
    missing = [j for j in JOINTS if j not in servos]
    if missing:
        raise UserError(f"physics model: no servo for joint(s) {', '.join(missing)}")
    s = settings
    height = geo.thigh_m + geo.shin_m if hip_height_m is None else hip_height_m
    tc, dr = s.contact_timeconst_s, s.contact_dampratio
    actuators = "\n    ".join(
        f'<motor name="{j}" joint="{j}" ctrllimited="true" ctrlrange="{-servos[j].max_torque_nm:.6g} {servos[j].max_torque_nm:.6g}"/>'
        for j in JOINTS)
    pitch = (f'<joint name="pitch" type="hinge" axis="0 -1 0" frictionloss="{s.pitch_friction_nm:.6g}"/>'
             if s.pitch == "free" else "")
    L, mp = s.pole_length_m, s.pole_mass_kg
    if s.mount == "stand":
        body = _robot(geo, servos, s, f"0 0 {STAND_HEIGHT_M:.6g}", "")
    else:
        rod = (mp * L**2 / 12.0, 1e-6 * mp, mp * L**2 / 12.0)  # a thin rod along y (its own spin: negligible)
        robot = _robot(geo, servos, s, f"0 {-L:.6g} 0", pitch)
        body = f"""<body name="pole_yaw" pos="0 {L:.6g} {height:.6g}">
      <joint name="pole_yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
      <body name="pole">
        <joint name="pole_elevation" type="hinge" axis="-1 0 0"/>
        {_inertial((0.0, -L / 2, 0.0), mp, rod)}
        <geom name="pole" type="capsule" fromto="0 0 0 0 {-L:.6g} 0" size="0.005" rgba=".75 .75 .8 1" mass="0" contype="0" conaffinity="0"/>
        {robot}
      </body>
    </body>"""
    w, h = render_size
    return f"""<mujoco model="redbot">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{s.timestep_s:.6g}" integrator="{s.integrator}" gravity="0 0 -9.81"/>
  <default><geom solref="{tc:.6g} {dr:.6g}"/></default>
  <visual><global offwidth="{w}" offheight="{h}"/><quality shadowsize="0"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".85 .85 .85" rgb2=".7 .7 .7" width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="16 16"/>
  </asset>
  <worldbody>
    <light pos="0 -1 2" dir="0 0.5 -1" directional="true"/>
    {_floor(s)}
    {body}
  </worldbody>
  <actuator>
    {actuators}
  </actuator>
</mujoco>
"""


def build_model(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings = PhysicsSettings(), **kwargs):
    """The compiled `mujoco.MjModel` of `build_mjcf`."""
    import mujoco

    try:
        return mujoco.MjModel.from_xml_string(build_mjcf(geo, servos, settings, **kwargs))
    except ValueError as exc:
        raise UserError(f"physics model: MuJoCo rejected the generated model ({exc})") from None
