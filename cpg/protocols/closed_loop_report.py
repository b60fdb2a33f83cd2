"""Rows and sentences of the closed-loop report section (issue 22), from the stage's JSON results."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from .closed_loop import fell90_push, robustness_cells, robustness_summary


def what_it_does(term: Mapping[str, Any], pulse_ticks: int | None, tick_s: float = 0.02) -> str:
    """A sentence for one evolved term: which sensor, into which neuron, exciting or inhibiting, when."""
    v = term["current"]
    if v == 0.0:
        return "nothing (0)"
    act = "excites" if v > 0 else "inhibits"
    if term["kind"] == "pulse":
        side = term["input"].replace("_", " ")
        return (f"{side} touch-down {act} {term['neuron']} for {pulse_ticks} ticks ({1000 * pulse_ticks * tick_s:g} ms), "
                f"{abs(v):.3g} ({100 * abs(term['fraction_of_bound']):.0f} % of the bound): a phase reset")
    if term["input"].startswith("torso pitch"):
        return (f"{act} {term['neuron']} by {abs(v):.3g} per degree of torso pitch (NOT ON THE REDBOT: the ablation's sensor, "
                f"{100 * abs(term['fraction_of_bound']):.0f} % of the bound)")
    joint = term["input"].removesuffix("_angle").replace("_", " ")
    return (f"{act} {term['neuron']} by {abs(v):.3g} per degree of {joint} flexion "
            f"({'+' if v > 0 else '-'} angle feedback, {100 * abs(term['fraction_of_bound']):.0f} % of the bound)")


def term_rows(evolved: Sequence[Mapping[str, Any]], cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    rows = []
    for e in evolved:
        pulses = cfg["bases"][e["base"]].get("pulses") or {}
        for t in e["terms"]:
            ticks = pulses.get(t["input"], {}).get("ticks")
            rows.append({"base": e["base"], "pitch": e["pitch"], "input": t["input"], "kind": t["kind"], "neuron": t["neuron"],
                         "current": t["current"], "bound": t["bound"], "what it does": what_it_does(t, ticks)})
    return rows


def history_summary(evolved: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for e in evolved:
        g = e["generations"]
        rows.append({"base": e["base"], "pitch": e["pitch"], "generations": len(g), "evaluations": e["evaluations"],
                     "open loop score, generation 1": g[0]["open_loop_score"], "best score, generation 1": g[0]["best_score"],
                     "best score, last generation": g[-1]["best_score"], "open loop score, last generation": g[-1]["open_loop_score"],
                     "best standing fraction, last": g[-1]["best_standing_fraction"],
                     "open loop standing fraction, last": g[-1]["open_loop_standing_fraction"]})
    return rows


def selection_rows(evolved: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The final choice: each candidate's score on the whole scenario set."""
    return [{"base": e["base"], "pitch": e["pitch"], **c} for e in evolved for c in e.get("selection", [])]


def robustness_tables(results: Sequence[Mapping[str, Any]], survive_pct: float, walk_fraction: float):
    """(cells with base, summary rows with base, the issue's fell90 target per base and reading)."""
    cells, summary, targets = [], [], []
    for r in results:
        c = robustness_cells(r["rows"])
        cells += [{"base": r["base"], **x} for x in c]
        summary += [{"base": r["base"], **x} for x in robustness_summary(c, survive_pct, walk_fraction)]
        for sign, t in fell90_push(c, r["pitch"], "open loop", "closed loop").items():
            targets.append({"base": r["base"], "pitch": r["pitch"], "direction": sign,
                            "smallest push felling >= 90 % open loop (N s)": t["push_n_s"] if t else None,
                            "open loop survival %": t["open_survival_pct"] if t else None,
                            "closed loop survival %": t["closed_survival_pct"] if t else None,
                            "target met (closed >= 90 %)": ("yes" if t["closed_survival_pct"] >= 90 else "no") if t else
                            "no such push (the open loop survives every push of the set)"})
        payload = [x for x in c if x["kind"] == "payload" and x["value"] == 0.5]
        for x in payload:
            targets.append({"base": r["base"], "pitch": r["pitch"], "direction": f"+50 % mass, {x['controller']}",
                            "closed loop survival %": x["survival_pct"] if x["controller"] == "closed loop" else None,
                            "open loop survival %": x["survival_pct"] if x["controller"] == "open loop" else None,
                            "target met (closed >= 90 %)": (("yes" if x["survival_pct"] >= 90 else "no")
                                                            if x["controller"] == "closed loop" else "-")})
    return cells, summary, targets


def prc_rows(responses: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for r in responses:
        for label, curve in r["prc"].items():
            for p in curve:
                rows.append({"base": r["base"], "pitch": r["pitch"], "controller": label, "phase": p["phase"],
                             "fell": p["fell"], "phase shift (periods)": p["phase_shift_periods"]})
    return rows


def drive_rows(responses: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for r in responses:
        if not r.get("drive"):
            continue
        for label, key in (("closed loop", "run"), ("zero feedback (open loop + drive)", "zero_feedback_run")):
            run = r["drive"].get(key)
            for s in (run or {}).get("segments", []):
                rows.append({"base": r["base"], "pitch": r["pitch"], "controller": label, "target (Hz)": s["target_hz"],
                             "drive level": s["drive"], "reachable by the drive map": "yes" if s["reachable"] else "no",
                             "settled (Hz)": s["settled_hz"], "settled / target - 1": s["settled_vs_target"],
                             "strides to settle": s["strides_to_settle"], "last stride (Hz)": s["last_stride_hz"],
                             "fell at (s)": run["fell_at_s"]})
    return rows


def prc_span(responses: Sequence[Mapping[str, Any]]) -> str:
    parts = []
    for r in responses:
        y = np.array([p["phase_shift_periods"] for p in r["prc"]["closed loop"]], dtype=float)
        if np.isfinite(y).any():
            parts.append(f"{r['base']} pitch {r['pitch']}: closed loop {np.nanmin(y):+.3f} .. {np.nanmax(y):+.3f} periods")
        else:
            parts.append(f"{r['base']} pitch {r['pitch']}: every perturbed closed-loop run fell")
    return "; ".join(parts)
