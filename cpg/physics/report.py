"""Rows of the physics report tables, from the per-gait summaries (`cpg.physics.evaluate.summary`)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from cpg.robot import JOINTS

from .evaluate import gait_label


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


def verdict_rows(summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The verdict table: one row per gait and reading of the pole."""
    rows = []
    for s in summaries:
        m, v = s["metrics"], s["verdict"]
        rows.append({
            "gait": gait_label(s["gait"]), "pitch": s["pitch"], "walks": _yes(v["walks"]),
            "failed checks": ", ".join(v["failed"]) or "-", "strides": m["strides"],
            "fell at (s)": m["fell_at_s"] if m["fell"] else None,
            "speed (m/s)": m["speed_m_s"], "ideal no-slip (m/s)": m["ideal_speed_m_s"],
            "speed / ideal": m["speed_fraction_of_ideal"],
            "flight %": 100 * m["flight"], "raw flight %": 100 * m["support"]["flight"],
            "flight need %": 100 * m["flight_need"],
            "flight - need (pp)": m["flight_excess_pp"],
            "ballistic flight need %": 100 * m["flight_need_ballistic"],
            "landings per period L / R": "/".join(f"{x:.2f}" for x in m["landings_per_period"]),
            "alternating share": m["alternating_share"],
            "scuffs per stride": m["scuffs_per_stride"], "swing time in contact %": m["scuff_swing_pct"],
            "slip (m per m)": m["slip_per_m"], "cost of transport": m["cost_of_transport"],
            "saturation % (worst joint)": m["saturation_pct"],
            **{f"tracking rms {j} (deg)": m["joints"][j]["tracking_rms_deg"] for j in JOINTS},
            "pitch max (deg)": m["pitch_max_deg"],
        })
    return rows


def disturbance_rows(disturbances: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The open-loop baseline: per gait and reading, survival % per kind of scenario and the nominal distance."""
    rows = []
    for d in disturbances:
        by_kind: dict[str, list] = {}
        for r in d["rows"]:
            by_kind.setdefault(r["kind"], []).append(r)
        nominal = by_kind.get("nominal", [{}])[0]
        row = {"gait": gait_label(d["gait"]), "pitch": d["pitch"],
               "nominal": "falls" if nominal.get("fell_at_s") is not None else "stands",
               "nominal distance (m)": nominal.get("distance_m")}
        for kind, group in by_kind.items():
            if kind == "nominal":
                continue
            row[f"{kind} survival %"] = 100.0 * sum(r["survived"] for r in group) / len(group)
        pushes = by_kind.get("push", [])
        for magnitude in sorted({r["value"] for r in pushes}):
            group = [r for r in pushes if r["value"] == magnitude]
            row[f"push {magnitude:+g} N s survival %"] = 100.0 * sum(r["survived"] for r in group) / len(group)
        disturbed = [r["survived"] for r in d["rows"] if r["kind"] != "nominal"]
        row["all disturbed survival %"] = 100.0 * sum(disturbed) / max(len(disturbed), 1)
        rows.append(row)
    return rows


def ladder_rows(disturbances: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The push ladder (results/physics/push_ladder.csv): per gait, reading and direction, fell90, the footing
    equivalent, the cap and the largest impulse survived at each phase (`cpg.physics.disturbance.push_ladder`)."""
    rows = []
    for d in disturbances:
        for lad in d.get("ladder", []):
            row = {"gait": gait_label(d["gait"]), "pitch": d["pitch"], "direction": lad["direction"],
                   "nominal falls": _yes(lad["nominal_fell"]),
                   "fell90 (N s)": "0 (falls undisturbed)" if lad["nominal_fell"] else lad["fell90_n_s"]
                   if lad["fell90_n_s"] is not None else f"> {lad['cap_n_s']:g}",
                   "lost footing 90 (N s)": lad["lost_footing90_n_s"] if lad["lost_footing90_n_s"] is not None
                   else (f"> {lad['cap_n_s']:g}" if lad.get("footing_measured", True) else "not measured (batched pushes)"),
                   "mean distance at the cap (m)": lad["rungs"][-1].get("mean_distance_m"),
                   "cap (N s)": lad["cap_n_s"], "runs": sum(g["simulated"] for g in lad["rungs"])}
            for phase, value in zip(lad["phases"], lad["largest_survived_n_s"]):
                row[f"largest survived at phase {phase:.3f} (N s)"] = value
            rows.append(row)
    return rows


def glued_rows(summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for s in summaries:
        for joint in JOINTS:
            g = s["glued"][joint]
            rows.append({
                "gait": gait_label(s["gait"]), "joint": joint, "servo": g["servo"],
                "peak motor torque (N m)": g["peak_torque_nm"], "torque / limit": g["torque_fraction"],
                "time over torque limit %": g["torque_exceeded_pct"], "torque peak in": g["torque_peak_in"],
                "torque peak phase": g.get("torque_peak_phase"),
                "peak speed (rad/s)": g["peak_speed_rad_s"], "speed / limit": g["speed_fraction"],
                "time over speed limit %": g["speed_exceeded_pct"], "speed peak in": g["speed_peak_in"],
            })
    return rows


def torque_difference_rows(summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for s in summaries:
        for joint in JOINTS:
            j = s["metrics"]["joints"][joint]
            rows.append({
                "gait": gait_label(s["gait"]), "pitch": s["pitch"], "joint": joint,
                "peak glued (N m)": j["peak_glued_torque_nm"], "peak contact sim (N m)": j["peak_torque_nm"],
                "rms glued - sim (N m)": j["rms_glued_minus_sim_nm"], "saturation %": j["saturation_pct"],
                "tracking rms (deg)": j["tracking_rms_deg"],
            })
    return rows


def search_rows(searches: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for s in searches:
        base = s["designs"]["kinematic"]
        for name, d in s["designs"].items():
            rows.append({
                "f (Hz)": s["frequency_hz"], "design": name, "hip amplitude x": d["genes"]["hip_amplitude"],
                "knee flexion x": d["genes"]["knee_flexion"], "knee lag (periods)": d["genes"]["knee_lag"] - 1.0,
                "speed (m/s)": d["speed_m_s"], "gain vs kinematic %": 100 * (d["speed_m_s"] / base["speed_m_s"] - 1)
                if base["speed_m_s"] > 0 else float("nan"),
                "slip (m per m)": d["slip_per_m"], "saturation %": d["saturation_pct"], "fell": _yes(d["fell"]),
                "walks": _yes(d["walks"]), "GA evaluations": s["evaluations"],
            })
    return rows


def what_to_change(summaries: Sequence[Mapping[str, Any]]) -> str:
    """One paragraph from the numbers: per reading, which gaits walk and which check fails the others."""
    text = []
    for pitch in sorted({s["pitch"] for s in summaries}):
        mine = [s for s in summaries if s["pitch"] == pitch]
        walking = [gait_label(s["gait"]) for s in mine if s["verdict"]["walks"]]
        counts: dict[str, int] = {}
        for s in mine:
            for check in s["verdict"]["failed"]:
                counts[check] = counts.get(check, 0) + 1
        failing = ", ".join(f"{k} ({n})" for k, n in sorted(counts.items(), key=lambda kv: -kv[1])) or "none"
        text.append(f"Pitch {pitch}: {len(walking)} of {len(mine)} gaits walk ({', '.join(walking) or 'none'}); "
                    f"failed checks (gaits): {failing}.")
    return " ".join(text)


def comparison_rows(summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Thesis vs this project, for the report's scorecard (chapter 6: what the thesis says about walking)."""
    rows = []
    for pitch in sorted({s["pitch"] for s in summaries}):
        canonical = [s for s in summaries if s["gait"].startswith("canonical_") and s["pitch"] == pitch]
        if not canonical:
            continue
        walking = [s for s in canonical if s["verdict"]["walks"]]
        freqs = sorted(s["frequency_hz"] for s in canonical)
        rows.append({"quantity": f"gaits that walk, 0.5 - 3 Hz (Canonical application), pitch {pitch}", "thesis": "0.5 - 3 Hz",
                     "ours": f"{len(walking)} of {len(canonical)} ({freqs[0]:g} - {freqs[-1]:g} Hz)",
                     "match": _yes(len(walking) == len(canonical)),
                     "note": "the thesis' range is the RedBot's; ours: the verdict of docs/physics.md (20 strides, no fall, "
                             "alternating steps, no hop, speed within the bounds of the no-slip speed)"})
    slips = [s["metrics"]["slip_per_m"] for s in summaries if s["metrics"]["slip_per_m"] is not None]
    if slips:
        rows.append({"quantity": "stance-foot slip", "thesis": "", "ours": f"{min(slips):.2f} - {max(slips):.2f}",
                     "unit": "m per m walked", "note": "the thesis assumed none (100 % friction); the real robot's feet slipped"})
    return rows
