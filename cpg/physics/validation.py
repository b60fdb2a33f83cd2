"""The model against the thesis' own hardware observations (issue 21, item 2).

- `dspic_commands`: a controller run as the dsPIC ran it: each 20 ms of network took 40 ms of
  wall time (21 ms of work per 20 ms tick, so every PWM update waited for the next 20 ms frame),
  so the same command sequence plays at twice the period: 1.5 Hz becomes 0.75 Hz, the
  setpoint changes every 40 ms;
- `playback_commands`: the human controller's playback table (one period of 20 ms rows computed
  on the PC, uploaded and replayed in a loop);
- `miscaled`: the angle-to-pulse-width error the thesis found (a knee commanded to 120 deg
  reached 140 deg): the servo's setpoint is the command's flexion scaled about straight (180);
- `knee_fault_effect`: what Figure 45 shows (the right foot skims the floor in swing, each trip
  makes the left hip angle rise briefly), measured on a faulty and a correct run on one time axis;
- `validation_rows`: the observation / model result / agrees? table.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.robot import JOINTS

from .metrics import debounced
from .simulate import Commands, Trajectory


def dspic_commands(controller_path: str | Path, duration_s: float, frame_s: float, backend: str = "numba") -> Commands:
    """`duration_s` of the controller's ticks, one per `frame_s` (the dsPIC: 40 ms per 20 ms network tick)."""
    from .gaits import controller_commands

    ticks = controller_commands(controller_path, duration_s * 0.02 / frame_s + 1e-9, backend)
    if abs(ticks.tick_s - 0.02) > 1e-12:
        raise UserError(f"{controller_path}: expected a 20 ms controller tick, got {ticks.tick_s!r} s")
    return Commands(ticks.angles_deg, frame_s, t0_s=frame_s)


def playback_commands(table_path: str | Path, duration_s: float, tick_s: float = 0.02) -> tuple[Commands, float]:
    """The playback table replayed row by row in a loop, one row per tick, as the robot did; and its frequency (Hz)."""
    from .gaits import read_gait_csv

    _, angles = read_gait_csv(table_path)
    n = int(round(duration_s / tick_s))
    rows = np.resize(angles, (n, angles.shape[1]))  # repeats the rows cyclically
    return Commands(rows, tick_s, t0_s=tick_s), 1.0 / (len(angles) * tick_s)


def miscaled(commands: Commands, joint: str, commanded_deg: float, reached_deg: float) -> Commands:
    """The servo setpoints of a wrong transfer function: flexion (180 - angle) scaled so `commanded_deg` gives `reached_deg`."""
    if joint not in JOINTS:
        raise UserError(f"physics.validation.knee_fault.joint must be one of {', '.join(JOINTS)}, got {joint!r}")
    if not (commanded_deg < 180.0 and reached_deg <= 180.0):
        raise UserError("physics.validation.knee_fault: commanded_deg must be below 180 and reached_deg at most 180")
    a = commands.angles_deg.copy()
    k = JOINTS.index(joint)
    a[:, k] = 180.0 - (180.0 - a[:, k]) * (180.0 - reached_deg) / (180.0 - commanded_deg)
    return Commands(a, commands.tick_s, commands.t0_s)


def knee_fault_effect(faulty: Trajectory, correct: Trajectory, swing: np.ndarray, *, period_s: float, swing_leg: int = 1,
                      other_hip: int = 0, after_s: float = 0.1, settle_s: float = 0.5,
                      debounce_s: float = 0.03) -> dict[str, float]:
    """Scuffs of the swing leg, and the other hip's bump after each, faulty vs correct run on one time axis.

    `swing` (steps, 2): the commands hold the foot in swing (the intended gait: the correct commands).
    A scuff is a contact onset (debounced as the verdict's landings) of the swing leg's foot while it is
    commanded in swing. The other hip gets
    the same commands in both runs, so its angle difference (faulty - correct) is what the fault did to it;
    the bump is that difference's rise within `after_s` after each faulty-run scuff, averaged over the
    scuffs, against the same statistic half a period later (no scuff there: the control).
    """
    n = min(len(faulty.t_s), len(correct.t_s), len(swing))
    start = int(round(settle_s / faulty.dt_s))

    def onsets(traj):
        c = debounced(traj.contact[:n], traj.dt_s, debounce_s)[:, swing_leg]
        on = np.zeros(n, dtype=bool)
        on[1:] = c[1:] & ~c[:-1]
        on[:start] = False
        return np.flatnonzero(on & swing[:n, swing_leg])

    events = onsets(faulty)
    seconds = max((n - start) * faulty.dt_s, 1e-9)
    width = int(round(after_s / faulty.dt_s))
    half = int(round(0.5 * period_s / faulty.dt_s))
    deviation = faulty.joint_deg[:n, other_hip] - correct.joint_deg[:n, other_hip]

    def rise(at):
        at = at[at + width < n]
        return float(np.mean([deviation[e:e + width].max() - deviation[e] for e in at])) if len(at) else 0.0

    return {"scuffs_per_s_faulty": len(events) / seconds, "scuffs_per_s_correct": len(onsets(correct)) / seconds,
            "other_hip_bump_deg": rise(events), "other_hip_bump_control_deg": rise(events + half),
            "swing_clearance_min_mm_faulty": float(1000 * _swing_clearance(faulty, swing, swing_leg, start, n)),
            "swing_clearance_min_mm_correct": float(1000 * _swing_clearance(correct, swing, swing_leg, start, n))}


def _swing_clearance(traj: Trajectory, swing: np.ndarray, leg: int, start: int, n: int) -> float:
    """Median over swings of the lowest sole height while the foot is commanded in swing (tick samples)."""
    spt = traj.steps_per_tick
    sole = traj.points_xz[:, leg, 2, 1]  # per tick
    sw = swing[spt - 1:n:spt, leg][: len(sole)]
    ticks = np.arange(len(sw)) * spt >= start
    mask = sw & ticks
    if not mask.any():
        return float("nan")
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    lows = [sole[a:b].min() for a, b in zip(edges[::2], edges[1::2])]
    return float(np.median(lows))


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


def ladder_summary(ladders: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """'; push ladder ...': the fell90 impulse of every gait's ladder (`cpg.physics.disturbance.push_ladder`), both ways."""
    if not ladders:
        return ""
    caps = sorted({d["cap_n_s"] for lad in ladders.values() for d in lad})
    rungs = sorted({g["impulse_n_s"] for lad in ladders.values() for d in lad for g in d["rungs"]})
    if not rungs:
        return ""
    head = f"; push ladder ({len(ladders)} gaits, {rungs[0]:g}-{rungs[-1]:g} N s, both ways, 8 phases): "
    values = [d["fell90_n_s"] for lad in ladders.values() for d in lad]
    if all(d["nominal_fell"] for lad in ladders.values() for d in lad):
        return head + "every gait falls undisturbed (fell90 0)"
    if all(v is None for v in values):
        return head + f"no rung fells 90 % of the phases of any gait (fell90 > {caps[-1]:g} N s, the cap)"
    def fell90(d: Mapping[str, Any]) -> str:
        return ">cap" if d["fell90_n_s"] is None else f"{d['fell90_n_s']:g}"

    return head + "fell90 " + ", ".join(f"{gait} {'/'.join(fell90(d) for d in lad)}" for gait, lad in sorted(ladders.items())) \
        + " N s (forward/backward)"


def validation_rows(summaries: Sequence[Mapping[str, Any]], runs: Mapping[str, Mapping[str, Any]],
                    pushes: Mapping[str, Any], max_excess_pp: float) -> list[dict[str, str]]:
    """The table: per reading, each observation of the thesis against the model's result."""
    rows = []
    for pitch in sorted({s["pitch"] for s in summaries}):
        mine = [s for s in summaries if s["pitch"] == pitch]
        over = [s for s in mine if s["metrics"]["flight_excess_pp"] > max_excess_pp]
        excess = [s["metrics"]["flight_excess_pp"] for s in mine]
        rows.append({
            "reading": f"pitch {pitch}", "observation": "\"The RedBot cannot run\" (section 6.1): flight no more than the "
            f"commands' glued kinematics need + {max_excess_pp:g} pp, every gait",
            "model": f"flight - need {min(excess):+.1f} to {max(excess):+.1f} pp; over the bound: "
                     + (", ".join(f"{s['gait']} ({s['metrics']['flight_excess_pp']:+.0f})" for s in over) or "none")
                     + "; flight - ballistic need (a body the glued legs can only push): "
                     + ", ".join(f"{s['gait']} {s['metrics']['flight_excess_ballistic_pp']:+.0f}" for s in mine),
            "agrees": _yes(not over)})
        for key, text in (("dspic", "Reduced Double Bump Network 2 on the dsPIC (0.75 Hz, PWM every 40 ms) walked, with slip"),
                          ("playback", "The human controller's playback table \"walked very well\", the feet slipping")):
            r = runs.get(f"{key}_{pitch}")
            if r is None:
                continue
            m = r["metrics"]
            ok = (not m["fell"]) and m["distance_m"] > 0 and m["slip_per_m"] > 0.05
            rows.append({"reading": f"pitch {pitch}", "observation": text,
                         "model": (f"fell at {m['fell_at_s']:.1f} s" if m["fell"] else f"no fall in {r['simulated_s']:.0f} s")
                         + f"; {m['speed_m_s']:.3f} m/s ({m['speed_fraction_of_ideal']:.2f} of no-slip), slip "
                         f"{m['slip_per_m']:.2f} m/m, flight {100 * m['flight']:.0f} % (need "
                         f"{100 * m['flight_need']:.0f} %); full verdict: {'walks' if r['verdict']['walks'] else 'fails ' + ', '.join(r['verdict']['failed'])}",
                         "agrees": _yes(ok)})
        k = runs.get(f"knee_fault_{pitch}")
        if k is not None:
            e = k["effect"]
            fell = k["metrics"]["fell"]
            when = f" (the faulty run fell at {k['metrics']['fell_at_s']:.1f} s)" if fell else ""
            rows.append({"reading": f"pitch {pitch}",
                         "observation": "Knee commanded 120 deg reaching 140 (Figure 45): the swing foot skims the floor",
                         "model": f"swing-foot scuffs {e['scuffs_per_s_faulty']:.2f}/s (correct knee {e['scuffs_per_s_correct']:.2f}/s); "
                                  f"median lowest swing sole {e['swing_clearance_min_mm_faulty']:.1f} mm (correct "
                                  f"{e['swing_clearance_min_mm_correct']:.1f} mm){when}",
                         "agrees": _yes(not fell and e["scuffs_per_s_faulty"] > 2 * e["scuffs_per_s_correct"]
                                        and e["swing_clearance_min_mm_faulty"] < e["swing_clearance_min_mm_correct"])})
            rows.append({"reading": f"pitch {pitch}",
                         "observation": "... and each time it trips the opposite (left) hip angle rises briefly (Figure 45)",
                         "model": f"left hip (faulty - correct run) rises {e['other_hip_bump_deg']:.2f} deg within 0.1 s of a "
                                  f"scuff; half a period later {e['other_hip_bump_control_deg']:.2f} deg{when}",
                         "agrees": _yes(not fell and e["other_hip_bump_deg"] > 2 * e["other_hip_bump_control_deg"])})
        p = pushes.get(pitch)
        if p is not None:
            ok = p["smallest_survival_pct"] <= 50.0
            rows.append({"reading": f"pitch {pitch}",
                         "observation": "Open loop \"any disturbance to the RedBot will cause it to fall\"",
                         "model": f"{p['gait']}: undisturbed {'falls' if p['nominal_fell'] else 'stands'}; pushes of "
                                  f"{p['smallest_n_s']:g} N s survived {p['smallest_survival_pct']:.0f} % of phases, all "
                                  f"pushes {p['survival_pct']:.0f} %" + ladder_summary(p.get("ladders", {})),
                         "agrees": _yes(ok)})
    return rows
