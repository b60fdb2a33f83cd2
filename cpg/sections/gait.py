"""The gait stage's section rule (rule gait_ingest): the human gait time series -> the gait cycle
(`cpg.gait.ingest_gait`), its figure, summary.json and the report section (the human cycle in RedBot conventions
against the thesis' 8.1).
"""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

from cpg import reporting as rp
from cpg.analysis.gait import knee_bumps
from cpg.gait import ingest_gait, write_cycle
from cpg.plots.gait import plot_cycle

#: how the report names the hip column of the default `gait.hip_angle`
HIP_FLEXION_TEXT = ("hip_flexion_*_deg (pelvis-relative, the analogue of GaitLab HIP FLEXEXT; the RedBot pelvis cannot "
                    "tilt, so it is also the robot hip angle from the vertical)")


def summary(ingest, cfg: Mapping, series: str, events: str) -> dict:
    """results/gait/summary.json: strides, ranges, the drift removed at the seam and the knee's double bump."""
    cycle, bumps = ingest.cycle, knee_bumps(ingest.cycle, cfg["reference_leg"])
    return {
        "source": series,
        "events": events,
        "reference_leg": cfg["reference_leg"],
        "hip_angle": cfg["hip_angle"],
        "samples_per_cycle": len(cycle.phase),
        "stride_starts_s": ingest.stride_starts_s.tolist(),
        "stride_times_s": ingest.stride_times_s.tolist(),
        "stride_s": cycle.stride_s,
        "seam_drift_removed_deg": ingest.seam_drift_deg,
        "range_deg": {c: [float(v.min()), float(v.max())] for c, v in cycle.angles.items()},
        "knee_stance_bump": bumps.stance_bump,
        "knee_mid_stance": bumps.mid_stance,
        "knee_swing_bump": bumps.swing_bump,
    }


def section_parts(ingest, cfg: Mapping, series: str, figure: str) -> list[str]:
    """The gait section's parts: source and method, the figure, the ranges, the comparison with the thesis."""
    cycle, ref = ingest.cycle, cfg["reference_leg"]
    hip = f"{ref}_hip_deg"
    b = knee_bumps(cycle, ref)
    stance_bump, mid_stance, swing_bump = b.stance_bump, b.mid_stance, b.swing_bump
    ranges = [
        {"column": c, "min (deg)": v.min(), "max (deg)": v.max(), "seam drift removed (deg)": ingest.seam_drift_deg[c]}
        for c, v in cycle.angles.items()
    ]
    return [
        rp.paragraph(
            f"Source: {series} (OpenSim example subject01, walk1; see data/gait/README.md), "
            f"in place of the thesis' GaitLab file peak.dst, which is not public. Hip: column "
            f"{HIP_FLEXION_TEXT if cfg['hip_angle'] == 'hip_flexion' else 'thigh_from_vertical_*_deg'}"
            f", positive forward. Knee: 180 - knee_flexion (180 deg = straight). "
            f"The cycle averages the {len(ingest.stride_times_s)} complete {ref} strides "
            f"(foot strike to foot strike, {', '.join(f'{t:.3f}' for t in ingest.stride_times_s)} s); "
            f"both legs are taken at the same instants. Each stride is resampled by a cubic spline on "
            f"{len(cycle.phase)} uniform phases; the mean stride's end-to-start mismatch is removed as a "
            f"linear drift so that the cycle closes, and later sampling uses a periodic spline (smooth at the seam)."
        ),
        rp.figure(figure, "Hip and knee angles over one gait cycle (RedBot conventions)."),
        rp.html_table(ranges, caption="Closed cycle: joint ranges and the drift removed at the seam"),
        rp.comparison_table([
            {"quantity": "reference leg", "thesis": "left (chosen arbitrarily, 8.1)", "ours": ref,
             "match": "yes" if ref == "left" else "no"},
            {"quantity": "knee double bump (stance flexion, mid-stance extension, swing flexion)",
             "thesis": "present (8.1, Figure 12)",
             "ours": f"{180 - stance_bump[0]:.1f} deg flexion at {stance_bump[1]:.0f} %, "
                     f"{180 - mid_stance[0]:.1f} at {mid_stance[1]:.0f} %, {180 - swing_bump[0]:.1f} at {swing_bump[1]:.0f} %",
             "match": "yes" if b.double_bump else "no"},
            {"quantity": "stride time", "thesis": "not stated (Figure 12 spans about 2 s)", "ours": f"{cycle.stride_s:.3f}",
             "unit": "s", "note": "the controllers time-scale the cycle to their own frequency"},
            {"quantity": f"{ref} hip range", "thesis": "not stated",
             "ours": f"{cycle.angles[hip].min():.1f} .. {cycle.angles[hip].max():.1f}", "unit": "deg"},
        ]),
    ]


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Ingest the rule's inputs `inp` (series, events); write `out` (cycle, figure, summary, section)."""
    cfg = config["gait"]
    ingest = ingest_gait(inp["series"], inp["events"], reference_leg=cfg["reference_leg"], hip_angle=cfg["hip_angle"],
                         samples_per_cycle=cfg["samples_per_cycle"])
    cycle = ingest.cycle
    log(f"{len(ingest.stride_times_s)} complete {cfg['reference_leg']} strides: "
        + ", ".join(f"{t:.4f} s" for t in ingest.stride_times_s))
    write_cycle(cycle, out["cycle"])
    plot_cycle(ingest, out["figure"], cfg["reference_leg"])
    with open(out["summary"], "w") as f:
        json.dump(summary(ingest, cfg, inp["series"], inp["events"]), f, indent=2)
    log(f"cycle {cycle.stride_s:.4f} s, {len(cycle.phase)} samples; seam drift removed: "
        + ", ".join(f"{c} {d:+.3f} deg" for c, d in ingest.seam_drift_deg.items()))
    rp.write_section(out["section"], "gait", "Human gait data", *section_parts(ingest, cfg, inp["series"], out["figure"]))
    log("done")
