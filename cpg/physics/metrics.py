"""What a physics run says about a gait: speed, slip, support phases, falls, servo limits.

Measured over the steady window (after `settle_s`):
- speed: hip displacement in x over the window's time;
- ideal no-slip speed: the speed the glued-foot kinematics promise, i.e. the mean backward
  speed of the stance foot relative to the hips in the commanded poses (`cpg.robot.pose`);
- slip: the integral of |v_x| of each foot's material point at its contact while it
  touches the floor (`Trajectory.slip_speed_m_s`), summed over the feet; slip per metre is
  that divided by the distance walked (inf when the robot does not move);
- support: the fraction of time with no foot (flight), one foot or both feet down, and the
  landings per second and foot (the gait frequency when every foot lands once per stride;
  more is a foot bouncing on the floor);
- saturation: the fraction of time a servo's torque sits at its stall torque;
- glued vs contact: the thesis' motor torque (`cpg.robot.analyse_torques` on the commands)
  against the simulated servo torque averaged over each 20 ms tick.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from cpg.robot import JOINTS, Geometry, Servo, analyse_torques, pose

from .simulate import Commands, Trajectory


def slip_distance(slip_speed_m_s: np.ndarray, contact: np.ndarray, dt_s: float) -> np.ndarray:
    """Per foot, metres the contact point travelled horizontally while touching the floor."""
    return np.sum(np.abs(slip_speed_m_s) * contact, axis=0) * dt_s


def support_fractions(contact: np.ndarray) -> dict[str, float]:
    feet = np.asarray(contact, dtype=bool).sum(axis=1)
    return {name: float(np.mean(feet == k)) for k, name in enumerate(("flight", "single", "double"))}


def touchdowns_per_s(contact: np.ndarray, duration_s: float) -> np.ndarray:
    """Per foot, landings per second: one per step in a clean gait, many when a foot chatters."""
    landings = np.sum(np.diff(np.asarray(contact, dtype=np.int8), axis=0) == 1, axis=0)
    return landings / duration_s


def ideal_speed(commands: Commands, geo: Geometry, first_tick: int = 0) -> float:
    """Mean speed of the commanded gait with the stance foot glued (m/s, + = forward).

    Between two samples the hips move by minus the displacement (relative to the hips) of a
    foot that is on the ground (the lowest, within 1e-9 m) at both samples. A hand-over
    (no foot down at both) counts as no motion: the instant of the switch is unknown, and
    in a walking gait it falls where the hips reverse, so the error is second order.
    """
    a = commands.angles_deg[first_tick:]
    p = pose(*(a[:, JOINTS.index(j)] for j in JOINTS), geo)
    x = np.stack([p.left.foot[:, 0] - p.left.hip[:, 0], p.right.foot[:, 0] - p.right.hip[:, 0]], axis=1)
    y = np.stack([p.left.foot[:, 1], p.right.foot[:, 1]], axis=1)
    down = y <= y.min(axis=1, keepdims=True) + 1e-9
    both = down[:-1] & down[1:]
    step = np.diff(x, axis=0)
    glued = np.where(both, step, 0.0).sum(axis=1) / np.maximum(both.sum(axis=1), 1)
    moved = np.where(both.any(axis=1), glued, 0.0)
    return float(-np.mean(moved) / commands.tick_s)


def tick_means(values: np.ndarray, steps_per_tick: int) -> np.ndarray:
    """(S, ...) per physics step -> (S / steps_per_tick, ...) means over each tick."""
    n = len(values) // steps_per_tick
    return values[: n * steps_per_tick].reshape(n, steps_per_tick, *values.shape[1:]).mean(axis=1)


def gait_metrics(traj: Trajectory, commands: Commands, geo: Geometry, servos: Mapping[str, Servo], *,
                 settle_s: float, frequency_hz: float | None = None) -> dict[str, Any]:
    """The per-gait numbers of the verdict table (see the module docstring)."""
    t0 = commands.t0_s + settle_s
    window = traj.t_s > t0
    if window.sum() < 2:
        raise ValueError("physics: the run is shorter than the settling time")
    k0 = int(np.argmax(window))
    x = traj.hip_xz[:, 0]
    duration = traj.t_s[-1] - traj.t_s[k0]
    distance = float(x[-1] - x[k0])
    speed = distance / duration
    slip = slip_distance(traj.slip_speed_m_s[window], traj.contact[window], traj.dt_s)
    first_tick = int(np.ceil(settle_s / commands.tick_s))
    ideal = ideal_speed(commands, geo, first_tick)
    fell = traj.fell_at_s is not None

    analysis = analyse_torques({j: commands.joint(j) for j in JOINTS}, commands.tick_s, geo)
    sim_tick = tick_means(traj.torque_nm, traj.steps_per_tick)
    glued = np.stack([analysis.joints[j].motor_nm for j in JOINTS], axis=1)
    steady = slice(first_tick, len(sim_tick))
    diff = sim_tick[steady] - glued[steady]
    finite = np.isfinite(diff).all(axis=1)

    joints = {}
    for k, joint in enumerate(JOINTS):
        limit = servos[joint].max_torque_nm
        peak_sim = float(np.abs(traj.torque_nm[window, k]).max())
        peak_glued = float(np.nanmax(np.abs(glued[steady, k])))
        joints[joint] = {
            "saturation_pct": float(100 * traj.saturated[window, k].mean()),
            "peak_torque_nm": peak_sim,
            "torque_fraction": peak_sim / limit,
            "peak_glued_torque_nm": peak_glued,
            "glued_torque_fraction": peak_glued / limit,
            "rms_glued_minus_sim_nm": float(np.sqrt(np.mean(diff[finite, k] ** 2))),
            "tracking_rms_deg": float(np.sqrt(np.mean((traj.joint_deg[window, k] - traj.command_deg[window, k]) ** 2))),
        }
    out = {
        "speed_m_s": speed,
        "ideal_speed_m_s": ideal,
        "speed_fraction_of_ideal": speed / ideal if abs(ideal) > 1e-9 else float("nan"),
        "distance_m": distance,
        "slip_m": float(slip.sum()),
        "slip_per_m": float(slip.sum() / abs(distance)) if abs(distance) > 1e-6 else float("inf"),
        "support": support_fractions(traj.contact[window]),
        "touchdowns_per_s": float(touchdowns_per_s(traj.contact[window], duration).mean()),
        "fell": fell,
        "fell_at_s": traj.fell_at_s,
        "hip_height_min_m": float(traj.hip_xz[window, 1].min()),
        "hip_height_max_m": float(traj.hip_xz[window, 1].max()),
        "saturation_pct": max(j["saturation_pct"] for j in joints.values()),
        "torque_fraction": max(j["torque_fraction"] for j in joints.values()),
        "glued_torque_fraction": max(j["glued_torque_fraction"] for j in joints.values()),
        "peak_normal_force_n": float(traj.normal_force_n[window].max()),
        "window_s": [float(traj.t_s[k0]), float(traj.t_s[-1])],
        "joints": joints,
    }
    if frequency_hz:
        out["stride_length_m"] = speed / frequency_hz
    return out


def verdict(metrics: Mapping[str, Any], *, min_speed_fraction: float, max_slip_per_m: float,
            max_saturation_pct: float) -> dict[str, Any]:
    """walks = no fall, forward at >= min_speed_fraction of the ideal speed; plus the two soft checks."""
    ideal = metrics["ideal_speed_m_s"]
    moves = ideal > 0 and metrics["speed_m_s"] >= min_speed_fraction * ideal
    return {
        "walks": bool(not metrics["fell"] and moves),
        "slip_ok": bool(metrics["slip_per_m"] <= max_slip_per_m),
        "saturation_ok": bool(metrics["saturation_pct"] <= max_saturation_pct),
        "torque_margin": 1.0 - metrics["torque_fraction"],
    }
