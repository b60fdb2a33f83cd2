"""What a physics run says about a gait, and the walking verdict (issue 21's honest "walks").

Measured over the steady window (after `settle_s`):
- speed: distance along the path / time; ideal no-slip speed: what the glued-foot kinematics
  of the commands promise (the stance foot's backward speed relative to the hips, `cpg.robot.pose`);
- flight: the fraction of time no foot touches the floor, each foot's contact debounced (a
  contact loss shorter than `debounce_s` is solver chatter at an edge or an impact bounce: in
  30 ms of free fall the hips drop 1.1 mm); the raw fraction is reported too. Its kinematic
  need (issue 21's): the fraction of command ticks whose glued-foot hip height has a vertical
  acceleration below -g (the commands themselves throw the body there); the hop detector fires
  when the model flies more than the need plus `max_flight_excess_pp` percentage points.
  Reported beside it, not judged: the ballistic need, the fraction of time a body on the glued
  legs is in the air when the legs can push it up but not pull it down (it leaves them where
  they decelerate faster than it falls, g or on the pole g (m + m_p / 2) / (m + m_p / 3), and
  flies on until it meets them again: `ballistic_flight`);
- landings: debounced touch-downs (a lift-off shorter than `debounce_s` is contact chatter, not
  a step), per foot and period, and whether left and right landings alternate;
- scuffing: contact of a foot the commands hold in swing (at least `swing_clearance_m` above the
  other foot in the glued kinematics): % of swing time in contact and scuffs (contact onsets in
  swing) per stride;
- slip: the integral of |v| along the path of each foot's material point at its contacts;
- cost of transport: the servos' absolute mechanical work sum |tau omega| dt over (weight x distance);
- tracking: RMS of achieved - commanded angle per joint; saturation: % of time a servo's drive is full.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from cpg.robot import GRAVITY_M_S2, JOINTS, Geometry, Servo, analyse_torques, pose

from .simulate import Commands, Trajectory


def slip_distance(slip_speed_m_s: np.ndarray, contact: np.ndarray, dt_s: float) -> np.ndarray:
    """Per foot, metres the contact point travelled along the path while touching the floor."""
    return np.sum(np.abs(slip_speed_m_s) * contact, axis=0) * dt_s


def support_fractions(contact: np.ndarray) -> dict[str, float]:
    feet = np.asarray(contact, dtype=bool).sum(axis=1)
    return {name: float(np.mean(feet == k)) for k, name in enumerate(("flight", "single", "double"))}


def debounced(contact: np.ndarray, dt_s: float, debounce_s: float) -> np.ndarray:
    """Per foot, the contact with every lift-off shorter than `debounce_s` filled in (chatter is not a step)."""
    c = np.asarray(contact, dtype=bool).copy()
    gap = int(round(debounce_s / dt_s))
    for foot in range(c.shape[1]):
        col = c[:, foot]
        on = np.flatnonzero(col)
        if len(on) < 2:
            continue
        holes = np.flatnonzero(np.diff(on) > 1)
        for h in holes:
            a, b = on[h], on[h + 1]
            if b - a - 1 < gap:
                col[a + 1:b] = True
    return c


def landings(contact: np.ndarray) -> list[tuple[int, int]]:
    """(step, foot) of every touch-down (contact onset after a lift-off), in time order."""
    c = np.asarray(contact, dtype=np.int8)
    out = []
    for foot in range(c.shape[1]):
        out += [(int(k) + 1, foot) for k in np.flatnonzero(np.diff(c[:, foot]) == 1)]
    return sorted(out)


def step_pattern(contact: np.ndarray, dt_s: float, frequency_hz: float, debounce_s: float) -> dict[str, Any]:
    """Landings per foot and period, and the share of consecutive landings by opposite feet."""
    c = debounced(contact, dt_s, debounce_s)
    periods = len(c) * dt_s * frequency_hz
    events = landings(c)
    per_foot = [sum(1 for _, f in events if f == foot) / periods for foot in (0, 1)]
    alternating = (float(np.mean([a[1] != b[1] for a, b in zip(events, events[1:])])) if len(events) > 1 else 0.0)
    return {"landings_per_period": per_foot, "alternating_share": alternating, "periods": periods}


def glued_hip_height(commands: Commands, geo: Geometry) -> np.ndarray:
    """Hip height per command tick with the lower foot on the ground (the thesis' kinematics)."""
    a = commands.angles_deg
    return pose(*(a[:, JOINTS.index(j)] for j in JOINTS), geo).hip_height


def kinematic_flight_need(commands: Commands, geo: Geometry, first_tick: int = 0) -> float:
    """Fraction of ticks whose glued-foot hip vertical acceleration is below -g (the commands throw the body there)."""
    z = glued_hip_height(commands, geo)[first_tick:]
    if len(z) < 3:
        return 0.0
    acc = (z[2:] - 2 * z[1:-1] + z[:-2]) / commands.tick_s**2
    return float(np.mean(acc < -GRAVITY_M_S2))


def ballistic_flight(legs_acceleration_m_s2: np.ndarray, dt_s: float, fall_m_s2: float) -> np.ndarray:
    """Per sample, whether a body the legs can only push is above them, from the legs' vertical acceleration.

    Relative to the legs the body accelerates at -(fall_m_s2 + a_legs): it leaves them where they accelerate
    downwards faster than it falls, and flies on its own velocity until it meets them again.
    """
    a = np.asarray(legs_acceleration_m_s2, dtype=np.float64)
    above = np.zeros(len(a), dtype=bool)
    gap = speed = 0.0
    for k, legs in enumerate(a.tolist()):
        relative = -fall_m_s2 - legs
        if gap > 0.0 or relative > 0.0:
            speed += relative * dt_s
            gap += speed * dt_s
            if gap <= 0.0:
                gap = speed = 0.0
            else:
                above[k] = True
    return above


def ballistic_flight_need(commands: Commands, geo: Geometry, first_tick: int = 0, *, fall_m_s2: float = GRAVITY_M_S2,
                          dt_s: float = 0.001, debounce_s: float = 0.0) -> float:
    """Fraction of time the commands' glued-foot kinematics put the hips in the air (`ballistic_flight`).

    The glued hip height's second difference over the ticks is its acceleration during each tick (the same
    quantity as `kinematic_flight_need`), sampled every `dt_s`; flights shorter than `debounce_s` are not counted
    (as for the model's flight).
    """
    z = glued_hip_height(commands, geo)
    acc = np.zeros(len(z))
    if len(z) >= 3:
        acc[1:-1] = (z[2:] - 2 * z[1:-1] + z[:-2]) / commands.tick_s**2
    per_tick = int(round(commands.tick_s / dt_s))
    above = ballistic_flight(np.repeat(acc, per_tick), dt_s, fall_m_s2)
    if debounce_s > 0:
        above = ~debounced(~above[:, None], dt_s, debounce_s)[:, 0]
    window = above[first_tick * per_tick:]
    return float(window.mean()) if len(window) else 0.0


def commanded_swing(commands: Commands, geo: Geometry, clearance_m: float) -> np.ndarray:
    """(ticks, 2) bool: the commands hold this foot at least `clearance_m` above the other (it should be in the air)."""
    a = commands.angles_deg
    p = pose(*(a[:, JOINTS.index(j)] for j in JOINTS), geo)
    left, right = p.left.foot[:, 1], p.right.foot[:, 1]
    return np.stack([left - right >= clearance_m, right - left >= clearance_m], axis=1)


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
                 settle_s: float, frequency_hz: float, debounce_s: float = 0.03,
                 swing_clearance_m: float = 0.005) -> dict[str, Any]:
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
    n_ticks = len(traj.t_s) // traj.steps_per_tick
    run_commands = Commands(commands.angles_deg[:n_ticks], commands.tick_s, commands.t0_s)
    ideal = ideal_speed(run_commands, geo, first_tick)
    need = kinematic_flight_need(run_commands, geo, first_tick)
    thrown = ballistic_flight_need(run_commands, geo, first_tick, fall_m_s2=traj.free_fall_m_s2, dt_s=traj.dt_s,
                                   debounce_s=debounce_s)
    fell = traj.fell_at_s is not None
    support = support_fractions(traj.contact[window])
    flight = support_fractions(debounced(traj.contact[window], traj.dt_s, debounce_s))["flight"]
    pattern = step_pattern(traj.contact[window], traj.dt_s, frequency_hz, debounce_s)

    swing = np.repeat(commanded_swing(run_commands, geo, swing_clearance_m), traj.steps_per_tick, axis=0)[window]
    contact_w = debounced(traj.contact[window], traj.dt_s, debounce_s)
    in_swing = swing.sum()
    scuff_time = float((contact_w & swing).sum() / in_swing) if in_swing else 0.0
    onset = np.zeros_like(contact_w)
    onset[1:] = contact_w[1:] & ~contact_w[:-1]
    scuffs = int((onset & swing).sum())

    power = np.abs(traj.torque_nm[window] * traj.joint_speed_rad_s[window]).sum(axis=1)
    work = float(power.sum() * traj.dt_s)
    cot = work / (traj.weight_n * abs(distance)) if abs(distance) > 1e-6 else float("inf")

    analysis = analyse_torques({j: run_commands.joint(j) for j in JOINTS}, commands.tick_s, geo)
    sim_tick = tick_means(traj.torque_nm, traj.steps_per_tick)
    glued = np.stack([analysis.joints[j].motor_nm for j in JOINTS], axis=1)
    steady = slice(first_tick, len(sim_tick))
    diff = sim_tick[steady] - glued[steady]
    finite = np.isfinite(diff).all(axis=1)

    joints = {}
    for k, joint in enumerate(JOINTS):
        limit = servos[joint].max_torque_nm
        peak_sim = float(np.abs(traj.torque_nm[window, k]).max())
        glued_k = glued[steady, k]
        peak_glued = float(np.nanmax(np.abs(glued_k))) if np.isfinite(glued_k).any() else float("nan")
        joints[joint] = {
            "saturation_pct": float(100 * traj.saturated[window, k].mean()),
            "peak_torque_nm": peak_sim,
            "torque_fraction": peak_sim / limit,
            "peak_glued_torque_nm": peak_glued,
            "glued_torque_fraction": peak_glued / limit,
            "rms_glued_minus_sim_nm": float(np.sqrt(np.mean(diff[finite, k] ** 2))) if finite.any() else float("nan"),
            "tracking_rms_deg": float(np.sqrt(np.mean((traj.joint_deg[window, k] - traj.command_deg[window, k]) ** 2))),
        }
    return {
        "speed_m_s": speed,
        "ideal_speed_m_s": ideal,
        "speed_fraction_of_ideal": speed / ideal if abs(ideal) > 1e-9 else float("nan"),
        "distance_m": distance,
        "strides": duration * frequency_hz,
        "slip_m": float(slip.sum()),
        "slip_per_m": float(slip.sum() / abs(distance)) if abs(distance) > 1e-6 else float("inf"),
        "support": support,
        "flight": flight,
        "flight_need": need,
        "flight_need_ballistic": thrown,
        "flight_excess_ballistic_pp": 100 * (flight - thrown),
        "flight_excess_pp": 100 * (flight - need),
        "landings_per_period": pattern["landings_per_period"],
        "alternating_share": pattern["alternating_share"],
        "scuff_swing_pct": 100 * scuff_time,
        "scuffs_per_stride": scuffs / max(duration * frequency_hz, 1e-9),
        "cost_of_transport": cot,
        "fell": fell,
        "fell_at_s": traj.fell_at_s,
        "hip_height_min_m": float(traj.hip_xz[window, 1].min()),
        "hip_height_max_m": float(traj.hip_xz[window, 1].max()),
        "pitch_max_deg": float(np.degrees(np.abs(traj.pitch_rad[window]).max())),
        "saturation_pct": max(j["saturation_pct"] for j in joints.values()),
        "torque_fraction": max(j["torque_fraction"] for j in joints.values()),
        "glued_torque_fraction": max(j["glued_torque_fraction"] for j in joints.values()),
        "tracking_rms_deg": max(j["tracking_rms_deg"] for j in joints.values()),
        "peak_normal_force_n": float(traj.normal_force_n[window].max()),
        "window_s": [float(traj.t_s[k0]), float(traj.t_s[-1])],
        "joints": joints,
        "stride_length_m": speed / frequency_hz,
    }


def verdict(metrics: Mapping[str, Any], rules: Mapping[str, Any]) -> dict[str, Any]:
    """walks = every check below holds; each check is reported on its own so a failure says which.

    `rules` is the config section ``physics.verdict``: min_strides, max_flight_excess_pp,
    speed_fraction ([low, high] of the no-slip speed), min_alternating_share,
    landings_per_period ([low, high] per foot), max_slip_per_m, max_saturation_pct.
    """
    lo, hi = rules["speed_fraction"]
    land_lo, land_hi = rules["landings_per_period"]
    ideal = metrics["ideal_speed_m_s"]
    fraction = metrics["speed_m_s"] / ideal if ideal > 1e-9 else float("nan")
    checks = {
        "enough_strides": bool(metrics["strides"] >= rules["min_strides"]),
        "no_fall": bool(not metrics["fell"]),
        "alternating": bool(metrics["alternating_share"] >= rules["min_alternating_share"]
                            and all(land_lo <= n <= land_hi for n in metrics["landings_per_period"])),
        "no_hop": bool(metrics["flight_excess_pp"] <= rules["max_flight_excess_pp"]),
        "speed_in_range": bool(ideal > 1e-9 and lo <= fraction <= hi),
    }
    failed = [k for k, ok in checks.items() if not ok]
    return {
        "walks": not failed,
        "failed": failed,
        **checks,
        "slip_ok": bool(metrics["slip_per_m"] <= rules["max_slip_per_m"]),
        "saturation_ok": bool(metrics["saturation_pct"] <= rules["max_saturation_pct"]),
        "torque_margin": 1.0 - metrics["torque_fraction"],
    }
