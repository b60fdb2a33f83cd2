"""Rows of the physics report tables, from the per-gait summaries (`cpg.physics.evaluate.summary`)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from cpg.robot import JOINTS

from .evaluate import gait_label


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


def verdict_rows(summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for s in summaries:
        m, v = s["metrics"], s["verdict"]
        rows.append({
            "gait": gait_label(s["gait"]), "walks": _yes(v["walks"]),
            "speed (m/s)": m["speed_m_s"], "ideal no-slip (m/s)": m["ideal_speed_m_s"],
            "speed / ideal": m["speed_fraction_of_ideal"],
            "slip (m per m)": m["slip_per_m"], "slip ok": _yes(v["slip_ok"]),
            "flight %": 100 * m["support"]["flight"], "single %": 100 * m["support"]["single"],
            "double %": 100 * m["support"]["double"], "landings per s and foot": m["touchdowns_per_s"],
            "fell": _yes(m["fell"]),
            "saturation % (worst joint)": m["saturation_pct"], "saturation ok": _yes(v["saturation_ok"]),
            "servo torque / limit (sim)": m["torque_fraction"],
            "glued torque / limit": m["glued_torque_fraction"],
            "glued speed margin": v["glued_speed_margin"],
        })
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
                "gait": gait_label(s["gait"]), "joint": joint,
                "peak glued (N m)": j["peak_glued_torque_nm"], "peak contact sim (N m)": j["peak_torque_nm"],
                "rms glued - sim (N m)": j["rms_glued_minus_sim_nm"], "saturation %": j["saturation_pct"],
                "tracking rms (deg)": j["tracking_rms_deg"],
            })
    return rows


def friction_rows(sweep: Mapping[str, Any]) -> list[dict[str, Any]]:
    return [{"friction": r["friction"], "walks": _yes(r["walks"]), "speed (m/s)": r["speed_m_s"],
             "ideal (m/s)": r["ideal_speed_m_s"], "slip (m per m)": r["slip_per_m"], "slip ok": _yes(r["slip_ok"]),
             "flight %": 100 * r["flight"], "saturation %": r["saturation_pct"], "fell": _yes(r["fell"])}
            for r in sweep["rows"]]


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


def what_to_change(summaries: Sequence[Mapping[str, Any]], cfg: Mapping[str, Any]) -> str:
    """One paragraph from the numbers: which gaits fail which check, and the lever for each."""
    failing = {"walk": [], "slip": [], "saturation": [], "glued": []}
    for s in summaries:
        label, v, m = gait_label(s["gait"]), s["verdict"], s["metrics"]
        if not v["walks"]:
            failing["walk"].append(label)
        if not v["slip_ok"]:
            failing["slip"].append(f"{label} ({m['slip_per_m']:.2f})")
        if not v["saturation_ok"]:
            worst = max(m["joints"], key=lambda j: m["joints"][j]["saturation_pct"])
            failing["saturation"].append(f"{label} ({worst} {m['joints'][worst]['saturation_pct']:.0f} %)")
        if m["glued_torque_fraction"] > 1:
            failing["glued"].append(f"{label} ({m['glued_torque_fraction']:.1f}x)")
    text = [f"{len(summaries) - len(failing['walk'])} of {len(summaries)} gaits walk."]
    if failing["walk"]:
        text.append(f"Not walking: {', '.join(failing['walk'])}.")
    if failing["saturation"]:
        text.append(f"Servos at their stall torque beyond {cfg['verdict']['max_saturation_pct']:g} % of the time: "
                    f"{', '.join(failing['saturation'])}; the knee commands step faster than a knee servo can follow "
                    f"(smoother knee filters, a smaller knee range, or stronger knee servos would change that).")
    if failing["slip"]:
        text.append(f"Slip above {cfg['verdict']['max_slip_per_m']:g} m per metre: {', '.join(failing['slip'])} "
                    f"(more friction, see the sweep, or a knee that lifts the swing foot earlier).")
    if failing["glued"]:
        text.append(f"The thesis' glued-foot analysis puts the motor torque over the stall torque for "
                    f"{', '.join(failing['glued'])}: it makes the stance knee accelerate the whole robot with the "
                    f"angle's second difference, which the contact simulation does not need (the boom and the feet "
                    f"share the load, the servo saturates and lags instead).")
    return " ".join(text)


def comparison_rows(summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Thesis vs this project, for the report's scorecard (SPEC 8: what the thesis says about walking)."""
    canonical = [s for s in summaries if s["gait"].startswith("canonical_")]
    walking = [s for s in canonical if s["verdict"]["walks"]]
    freqs = sorted(s["frequency_hz"] for s in canonical)
    slips = [s["metrics"]["slip_per_m"] for s in summaries if s["metrics"]["slip_per_m"] is not None]
    glued = [s["metrics"]["glued_torque_fraction"] for s in canonical]
    rows = []
    if canonical:
        rows.append({"quantity": "gaits that walk, 0.5 - 3 Hz (Canonical application)", "thesis": "0.5 - 3 Hz",
                     "ours": f"{len(walking)} of {len(canonical)} ({freqs[0]:g} - {freqs[-1]:g} Hz, contact simulation)",
                     "match": _yes(len(walking) == len(canonical)),
                     "note": "the thesis' range is the RedBot's; ours: no fall and >= the verdict's fraction of the no-slip speed"})
    if slips:
        rows.append({"quantity": "stance-foot slip", "thesis": "", "ours": f"{min(slips):.2f} - {max(slips):.2f}",
                     "unit": "m per m walked", "note": "the thesis assumed none (100 % friction); the real robot's feet slipped"})
    if glued:
        rows.append({"quantity": "peak motor torque / stall torque, glued-foot model", "thesis": "",
                     "ours": f"{min(glued):.2f} - {max(glued):.1f}", "unit": "1",
                     "note": "SPEC 8's formulas on our 20 ms commands; the contact simulation's servos stay at the stall torque"})
    return rows
