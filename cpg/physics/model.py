"""A planar MuJoCo model of the RedBot, generated from the geometry and servo tables.

Every number of the robot comes from `cpg.robot.Geometry` (redbot_geometry.csv) and
`cpg.robot.Servo` (table01); the rest are contact and servo-controller settings in
`PhysicsSettings` (config section ``physics``). Frame: x forward, z up, the legs swing
about -y, so a positive MuJoCo joint angle is the thesis' positive direction:

- hip joint q_hip = thesis hip angle (leg forward);
- knee joint q_knee = thesis knee angle - 180 deg (0 = straight, negative = bent, foot back).

The boom: the hip body slides in x and z; its pitch is locked (no hinge, the rigid boom
holds it) unless ``pitch: free``. Masses are the geometry table's point masses: the
hip/pole mass at the hip joints, each thigh's 17.5 mm below its hip, each shin's 20 mm
below its knee (the kinematics' reading of the table). Limbs are massless beams drawn as
capsules that touch nothing; only the spherical feet collide, with the floor only. The
foot sphere is inside the shin's end, so a straight vertical leg is exactly l1 + l1 long.
Servos are `<position>` actuators: kp, kv, and a force range of the servo's stall torque.
Joint stops (`hip_range_deg`, `knee_range_deg`): the knee cannot bend past straight; without
the stop a loaded stance knee buckled backwards to 210 deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

from cpg.errors import UserError
from cpg.robot import JOINTS, Geometry, Servo

#: a point mass still needs a positive-definite inertia: a solid sphere of this radius (m)
POINT_MASS_RADIUS_M = 0.002
HIP_BLOCK_HEIGHT_M = 0.08
LEG_SPACING_M = 0.03  # lateral offset of the legs from the centre plane (only drawn: the model is planar)


@dataclass(frozen=True)
class PhysicsSettings:
    """Contact and servo-controller settings (what the tables do not give)."""

    friction: float = 0.8
    pitch: str = "locked"  # "locked" (the boom holds it) or "free" (a hinge about -y)
    timestep_s: float = 0.001
    integrator: str = "implicitfast"
    foot_radius_m: float = 0.01
    kp_hip_nm_per_rad: float = 9.0
    kp_knee_nm_per_rad: float = 3.0
    kv_hip_nm_s_per_rad: float = 0.1
    kv_knee_nm_s_per_rad: float = 0.02
    armature_kg_m2: float = 1e-4
    contact_timeconst_s: float = 0.02
    contact_dampratio: float = 3.0
    slew_limit: bool = True  # ramp each servo's setpoint at most at its no-load speed
    hip_range_deg: tuple = (-90.0, 90.0)  # mechanical stops (thesis hip angle)
    knee_range_deg: tuple = (60.0, 180.0)  # mechanical stops: the knee cannot bend past straight (180)
    supply_v: float = 6.0

    def __post_init__(self):
        if self.pitch not in ("locked", "free"):
            raise UserError(f"physics: pitch must be 'locked' or 'free', got {self.pitch!r}")
        if self.integrator not in ("Euler", "RK4", "implicit", "implicitfast"):
            raise UserError(f"physics: integrator must be Euler, RK4, implicit or implicitfast, got {self.integrator!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("float",) and not (isinstance(value, (int, float)) and not isinstance(value, bool) and value >= 0
                                             and value == value and value != float("inf")):
                raise UserError(f"physics: {f.name} must be a finite number >= 0, got {value!r}")
        for name in ("hip_range_deg", "knee_range_deg"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not lo < hi:
                raise UserError(f"physics: {name} must be [low, high] with low < high, got {getattr(self, name)!r}")
            object.__setattr__(self, name, (lo, hi))
        if self.knee_range_deg[1] > 180.0:
            raise UserError(f"physics: knee_range_deg may not pass 180 (straight), got {self.knee_range_deg!r}")
        for name in ("timestep_s", "foot_radius_m", "contact_timeconst_s", "kp_hip_nm_per_rad", "kp_knee_nm_per_rad"):
            if getattr(self, name) <= 0:
                raise UserError(f"physics: {name} must be > 0, got {getattr(self, name)!r}")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "PhysicsSettings":
        """The settings named in a config mapping (unknown keys are ignored: they belong to the rule)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in cfg.items() if k in names})


def _inertial(pos_z: float, mass: float) -> str:
    i = 0.4 * mass * POINT_MASS_RADIUS_M**2
    return f'<inertial pos="0 0 {pos_z:.6g}" mass="{mass:.6g}" diaginertia="{i:.6g} {i:.6g} {i:.6g}"/>'


def _leg(side: str, y: float, geo: Geometry, settings: PhysicsSettings, rgba: str) -> str:
    r = settings.foot_radius_m
    l1, l2 = geo.thigh_m, geo.shin_m
    hip_lo, hip_hi = settings.hip_range_deg
    knee_lo, knee_hi = settings.knee_range_deg
    return f"""
      <body name="{side}_thigh" pos="0 {y:.6g} 0">
        <joint name="{side}_hip" type="hinge" axis="0 -1 0" armature="{settings.armature_kg_m2:.6g}"
               limited="true" range="{math.radians(hip_lo):.6g} {math.radians(hip_hi):.6g}"/>
        {_inertial(-geo.thigh_mass_offset_m, geo.thigh_mass_kg)}
        <geom name="{side}_thigh" type="capsule" fromto="0 0 0 0 0 {-l1:.6g}" size="0.006" rgba="{rgba}" contype="0" conaffinity="0"/>
        <body name="{side}_shin" pos="0 0 {-l1:.6g}">
          <joint name="{side}_knee" type="hinge" axis="0 -1 0" armature="{settings.armature_kg_m2:.6g}"
                 limited="true" range="{math.radians(knee_lo - 180.0):.6g} {math.radians(knee_hi - 180.0):.6g}"/>
          {_inertial(-geo.shin_mass_offset_m, geo.shin_mass_kg)}
          <geom name="{side}_shin" type="capsule" fromto="0 0 0 0 0 {-(l2 - r):.6g}" size="0.005" rgba="{rgba}" contype="0" conaffinity="0"/>
          <geom name="{side}_foot" type="sphere" pos="0 0 {-(l2 - r):.6g}" size="{r:.6g}" rgba="{rgba}"
                contype="0" conaffinity="1" condim="3" friction="{settings.friction:.6g} 0.005 0.0001"/>
          <site name="{side}_sole" pos="0 0 {-l2:.6g}" size="0.003"/>
        </body>
      </body>"""


def build_mjcf(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings = PhysicsSettings(), *,
               hip_height_m: float | None = None, render_size: tuple[int, int] = (320, 240)) -> str:
    """The MJCF text of the model (start height: straight legs plus 1 mm unless given)."""
    missing = [j for j in JOINTS if j not in servos]
    if missing:
        raise UserError(f"physics model: no servo for joint(s) {', '.join(missing)}")
    height = geo.thigh_m + geo.shin_m + 0.001 if hip_height_m is None else hip_height_m
    pitch = '<joint name="pitch" type="hinge" axis="0 -1 0"/>' if settings.pitch == "free" else ""
    tc, dr = settings.contact_timeconst_s, settings.contact_dampratio
    actuators = []
    for joint in JOINTS:
        kind = joint.split("_")[1]
        kp = settings.kp_hip_nm_per_rad if kind == "hip" else settings.kp_knee_nm_per_rad
        kv = settings.kv_hip_nm_s_per_rad if kind == "hip" else settings.kv_knee_nm_s_per_rad
        tau = servos[joint].max_torque_nm
        actuators.append(f'<position name="{joint}" joint="{joint}" kp="{kp:.6g}" kv="{kv:.6g}" '
                         f'forcelimited="true" forcerange="{-tau:.6g} {tau:.6g}"/>')
    w, h = render_size
    return f"""<mujoco model="redbot">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{settings.timestep_s:.6g}" integrator="{settings.integrator}" gravity="0 0 -9.81"/>
  <default><geom solref="{tc:.6g} {dr:.6g}"/></default>
  <visual><global offwidth="{w}" offheight="{h}"/><quality shadowsize="0"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".85 .85 .85" rgb2=".7 .7 .7" width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="40 2"/>
  </asset>
  <worldbody>
    <light pos="0 -1 2" dir="0 0.5 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 0.3 0.05" pos="19 0 0" material="grid" contype="1" conaffinity="0"
          friction="{settings.friction:.6g} 0.005 0.0001"/>
    <body name="hip" pos="0 0 {height:.6g}">
      <joint name="boom_x" type="slide" axis="1 0 0"/>
      <joint name="boom_z" type="slide" axis="0 0 1"/>
      {pitch}
      {_inertial(0.0, geo.hip_mass_kg)}
      <geom name="hip_block" type="box" size="0.02 {LEG_SPACING_M:.6g} {HIP_BLOCK_HEIGHT_M / 2:.6g}"
            pos="0 0 {HIP_BLOCK_HEIGHT_M / 2:.6g}" rgba=".5 .5 .55 1" contype="0" conaffinity="0"/>
      {_leg("left", -LEG_SPACING_M, geo, settings, ".12 .47 .71 1")}
      {_leg("right", LEG_SPACING_M, geo, settings, ".84 .15 .16 1")}
    </body>
  </worldbody>
  <actuator>
    {chr(10).join("    " + a for a in actuators).strip()}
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
