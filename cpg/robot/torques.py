"""The thesis' kinematic torque analysis (docs/model.md#the-redbot): gravity, net and motor torque per joint.

Each joint is looked at on its own, with every other joint rigid and the stance chain below
it fixed to the ground (the stance foot is glued: 100 % friction, no slip, no impact):

    tau_gravity = sum over the masses the joint moves of  -s M g l_x
    alpha_n     = (theta_{n+1} - 2 theta_n + theta_{n-1}) / dt^2
    omega_n     = (theta_{n-2} - 8 theta_{n-1} + 8 theta_{n+1} - theta_{n+2}) / (12 dt)
    I           = sum M r^2 ;   tau_net = I alpha ;   tau_motor = tau_net - tau_gravity

Signs (our choice, the thesis prints magnitudes): every torque is positive in the direction
that increases its joint angle (hip: leg forward; knee: straightening). ``l_x`` is the
horizontal offset of a mass from the joint, ``r`` its distance, ``s`` = +1 when increasing
the angle turns the moved masses anticlockwise in the (x forward, y up) plane, -1 otherwise.

Which masses a joint moves (the kinematics' point masses, `cpg.robot.kinematics`):
- swing leg (the higher foot): the hip moves its thigh and shin masses (s = +1), the knee
  its shin mass (s = +1): they hang from the joint;
- stance leg (the lower foot, fixed): the knee moves everything above it, i.e. its own
  thigh mass, the hip/pole mass and the other leg (s = -1, the thigh turns clockwise as
  the knee straightens); the hip moves the hip/pole mass and the other leg (s = -1).
On the real robot the boom also carries a moment (its pitch is held); the thesis' model
has no boom, so the stance torques here are what the legs would need without it. The
contact simulation (`cpg.physics`) measures the difference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from cpg.errors import UserError

from .kinematics import Geometry, pose
from .servos import JOINTS, Servo

GRAVITY_M_S2 = 9.81


def second_difference(theta: np.ndarray, dt: float, periodic: bool = False) -> np.ndarray:
    """alpha_n = (theta_{n+1} - 2 theta_n + theta_{n-1}) / dt^2; NaN at the ends unless periodic."""
    theta = np.asarray(theta, dtype=np.float64)
    if periodic:
        return (np.roll(theta, -1) - 2 * theta + np.roll(theta, 1)) / dt**2
    out = np.full_like(theta, np.nan)
    out[1:-1] = (theta[2:] - 2 * theta[1:-1] + theta[:-2]) / dt**2
    return out


def five_point_derivative(theta: np.ndarray, dt: float, periodic: bool = False) -> np.ndarray:
    """omega_n = (theta_{n-2} - 8 theta_{n-1} + 8 theta_{n+1} - theta_{n+2}) / (12 dt); NaN at the ends unless periodic."""
    theta = np.asarray(theta, dtype=np.float64)
    if periodic:
        r = lambda k: np.roll(theta, -k)  # noqa: E731  (r(k)[n] = theta[n + k])
        return (r(-2) - 8 * r(-1) + 8 * r(1) - r(2)) / (12 * dt)
    out = np.full_like(theta, np.nan)
    out[2:-2] = (theta[:-4] - 8 * theta[1:-3] + 8 * theta[3:-1] - theta[4:]) / (12 * dt)
    return out


@dataclass
class JointTorques:
    """One joint's series (N,): SI units, positive = towards a larger joint angle."""

    angle_rad: np.ndarray
    omega_rad_s: np.ndarray
    alpha_rad_s2: np.ndarray
    inertia_kg_m2: np.ndarray
    gravity_nm: np.ndarray
    net_nm: np.ndarray
    motor_nm: np.ndarray
    stance: np.ndarray  # bool: the joint's leg is the stance leg


@dataclass
class TorqueAnalysis:
    t_s: np.ndarray
    dt_s: float
    joints: dict[str, JointTorques]


def _moved_masses(p, leg: str, joint: str, geo: Geometry):
    """(pivot (N, 2), [(position (N, 2), mass)] as swing, same as stance) for one joint."""
    own, other = (p.left, p.right) if leg == "left" else (p.right, p.left)
    other_leg = [(other.thigh_mass, geo.thigh_mass_kg), (other.shin_mass, geo.shin_mass_kg)]
    if joint == "hip":
        swing = [(own.thigh_mass, geo.thigh_mass_kg), (own.shin_mass, geo.shin_mass_kg)]
        stance = [(own.hip, geo.hip_mass_kg)] + other_leg
        return own.hip, swing, stance
    swing = [(own.shin_mass, geo.shin_mass_kg)]
    stance = [(own.thigh_mass, geo.thigh_mass_kg), (own.hip, geo.hip_mass_kg)] + other_leg
    return own.knee, swing, stance


def _gravity_and_inertia(pivot, masses, sign: float, g: float) -> tuple[np.ndarray, np.ndarray]:
    tau = np.zeros(len(pivot))
    inertia = np.zeros(len(pivot))
    for position, mass in masses:
        r = position - pivot
        tau += -sign * mass * g * r[:, 0]
        inertia += mass * np.einsum("ij,ij->i", r, r)
    return tau, inertia


def static_torques(angles_deg: Mapping[str, np.ndarray], geo: Geometry = Geometry(), g: float = GRAVITY_M_S2):
    """Per joint (gravity torque, inertia, stance flag) for the poses given (degrees, RedBot conventions)."""
    series = _angle_series(angles_deg)
    p = pose(*(series[j] for j in JOINTS), geo)
    out = {}
    for joint in JOINTS:
        leg, kind = joint.split("_")
        stance = p.left_stance if leg == "left" else ~p.left_stance
        pivot, swing, held = _moved_masses(p, leg, kind, geo)
        tau_swing, i_swing = _gravity_and_inertia(pivot, swing, +1.0, g)
        tau_stance, i_stance = _gravity_and_inertia(pivot, held, -1.0, g)
        out[joint] = (np.where(stance, tau_stance, tau_swing), np.where(stance, i_stance, i_swing), stance)
    return out


def _angle_series(angles_deg: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    missing = [j for j in JOINTS if j not in angles_deg]
    if missing:
        raise UserError(f"torque analysis: no angles for joint(s) {', '.join(missing)}")
    return {j: np.atleast_1d(np.asarray(angles_deg[j], dtype=np.float64)) for j in JOINTS}


def analyse_torques(angles_deg: Mapping[str, np.ndarray], dt_s: float, geo: Geometry = Geometry(), *,
                    periodic: bool = False, g: float = GRAVITY_M_S2, t0_s: float = 0.0) -> TorqueAnalysis:
    """The thesis' torque analysis (docs/model.md#the-redbot) of joint-angle samples `dt_s` apart (degrees; hip + forward, knee 180 straight).

    The derivatives are NaN where the stencils run off the ends (2 samples for omega, 1 for
    alpha) unless `periodic` says the samples are exactly whole periods.
    """
    if not (np.isfinite(dt_s) and dt_s > 0):
        raise UserError(f"torque analysis: the sample spacing must be a positive number of seconds, got {dt_s!r}")
    series = _angle_series(angles_deg)
    n = len(series[JOINTS[0]])
    if n < 5 and not periodic:
        raise UserError(f"torque analysis: needs at least 5 samples for the 5-point derivative, got {n}")
    static = static_torques(series, geo, g)
    joints = {}
    for joint in JOINTS:
        theta = np.radians(series[joint])
        omega = five_point_derivative(theta, dt_s, periodic)
        alpha = second_difference(theta, dt_s, periodic)
        gravity, inertia, stance = static[joint]
        net = inertia * alpha
        joints[joint] = JointTorques(theta, omega, alpha, inertia, gravity, net, net - gravity, stance)
    return TorqueAnalysis(t0_s + dt_s * np.arange(n), float(dt_s), joints)


def servo_margins(analysis: TorqueAnalysis, servos: Mapping[str, Servo], period_s: float | None = None,
                  window: slice = slice(None)) -> dict[str, dict[str, float | str]]:
    """Per joint: peak |motor torque| and |omega| against the servo's limits, and where they are exceeded.

    Fractions are of the servo's stall torque / no-load speed (1 = at the limit); the
    ``*_exceeded_pct`` say how much of the time a limit is passed, ``*_peak_phase`` where in
    the gait period (0 .. 1 from the window's start) the peak falls, and in which support phase.
    """
    out = {}
    t = analysis.t_s[window]
    for joint, jt in analysis.joints.items():
        servo = servos[joint]
        motor = np.abs(jt.motor_nm[window])
        speed = np.abs(jt.omega_rad_s[window])
        stance = jt.stance[window]
        row: dict[str, float | str] = {"servo": servo.model}
        for name, values, limit, unit in (("torque", motor, servo.max_torque_nm, "nm"),
                                          ("speed", speed, servo.max_speed_rad_s, "rad_s")):
            valid = np.isfinite(values)
            if not valid.any():
                raise UserError(f"torque analysis: no finite {name} samples for {joint} in the window")
            k = int(np.nanargmax(values))
            row[f"peak_{name}_{unit}"] = float(values[k])
            row[f"{name}_limit_{unit}"] = float(limit)
            row[f"{name}_fraction"] = float(values[k] / limit)
            row[f"{name}_exceeded_pct"] = float(100.0 * np.mean(values[valid] > limit))
            row[f"{name}_peak_in"] = "stance" if stance[k] else "swing"
            if period_s:
                row[f"{name}_peak_phase"] = float(((t[k] - t[0]) / period_s) % 1.0)
        out[joint] = row
    return out
