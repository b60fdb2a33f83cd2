"""Rule gait_ingest: human gait time series -> results/gait/cycle.csv, figure, summary, report section."""

import json

import numpy as np

from cpg import reporting as rp
from cpg.gait import ingest_gait, write_cycle
from cpg.pipeline import setup
from cpg.plots.gait import plot_cycle

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["gait"]
out = smk.output

ingest = ingest_gait(
    smk.input.series,
    smk.input.events,
    reference_leg=cfg["reference_leg"],
    hip_angle=cfg["hip_angle"],
    samples_per_cycle=cfg["samples_per_cycle"],
)
cycle = ingest.cycle
log(f"{len(ingest.stride_times_s)} complete {cfg['reference_leg']} strides: "
    + ", ".join(f"{t:.4f} s" for t in ingest.stride_times_s))
write_cycle(cycle, out.cycle)
plot_cycle(ingest, out.figure, cfg["reference_leg"])


def extremum(col, fn, lo, hi):
    """(value, phase %) of the min or max of a cycle column within phase [lo, hi)."""
    y = cycle.angles[col]
    sel = np.flatnonzero((cycle.phase >= lo) & (cycle.phase < hi))
    k = sel[fn(y[sel])]
    return float(y[k]), float(100 * cycle.phase[k])


ref = cfg["reference_leg"]
knee = f"{ref}_knee_deg"
hip = f"{ref}_hip_deg"
# knee angle is 180 - flexion: flexion peaks are minima of the RedBot knee angle
stance_bump = extremum(knee, np.argmin, 0.0, 0.3)
mid_stance = extremum(knee, np.argmax, 0.3, 0.6)
swing_bump = extremum(knee, np.argmin, 0.6, 0.9)
summary = {
    "source": smk.input.series,
    "events": smk.input.events,
    "reference_leg": ref,
    "hip_angle": cfg["hip_angle"],
    "samples_per_cycle": len(cycle.phase),
    "stride_starts_s": ingest.stride_starts_s.tolist(),
    "stride_times_s": ingest.stride_times_s.tolist(),
    "stride_s": cycle.stride_s,
    "seam_drift_removed_deg": ingest.seam_drift_deg,
    "range_deg": {c: [float(v.min()), float(v.max())] for c, v in cycle.angles.items()},
    "knee_stance_bump": stance_bump,
    "knee_mid_stance": mid_stance,
    "knee_swing_bump": swing_bump,
}
with open(out.summary, "w") as f:
    json.dump(summary, f, indent=2)
double_bump = stance_bump[0] < mid_stance[0] - 5 and swing_bump[0] < stance_bump[0]
log(f"cycle {cycle.stride_s:.4f} s, {len(cycle.phase)} samples; seam drift removed: "
    + ", ".join(f"{c} {d:+.3f} deg" for c, d in ingest.seam_drift_deg.items()))

ranges = [
    {"column": c, "min (deg)": v.min(), "max (deg)": v.max(), "seam drift removed (deg)": ingest.seam_drift_deg[c]}
    for c, v in cycle.angles.items()
]
rp.write_section(
    out.section, "gait", "Human gait data",
    rp.paragraph(
        f"Source: {smk.input.series} (OpenSim example subject01, walk1; see data/gait/README.md), "
        f"in place of the thesis' GaitLab file peak.dst, which is not public. Hip: column "
        f"{'hip_flexion_*_deg (pelvis-relative, the analogue of GaitLab HIP FLEXEXT; the RedBot pelvis cannot tilt, so it is also the robot hip angle from the vertical)' if cfg['hip_angle'] == 'hip_flexion' else 'thigh_from_vertical_*_deg'}"
        f", positive forward. Knee: 180 - knee_flexion (180 deg = straight). "
        f"The cycle averages the {len(ingest.stride_times_s)} complete {ref} strides "
        f"(foot strike to foot strike, {', '.join(f'{t:.3f}' for t in ingest.stride_times_s)} s); "
        f"both legs are taken at the same instants. Each stride is resampled by a cubic spline on "
        f"{len(cycle.phase)} uniform phases; the mean stride's end-to-start mismatch is removed as a "
        f"linear drift so that the cycle closes, and later sampling uses a periodic spline (smooth at the seam)."
    ),
    rp.figure(out.figure, "Hip and knee angles over one gait cycle (RedBot conventions)."),
    rp.html_table(ranges, caption="Closed cycle: joint ranges and the drift removed at the seam"),
    rp.comparison_table([
        {"quantity": "reference leg", "thesis": "left (chosen arbitrarily, 8.1)", "ours": ref,
         "match": "yes" if ref == "left" else "no"},
        {"quantity": "knee double bump (stance flexion, mid-stance extension, swing flexion)",
         "thesis": "present (8.1, Figure 12)",
         "ours": f"{180 - stance_bump[0]:.1f} deg flexion at {stance_bump[1]:.0f} %, "
                 f"{180 - mid_stance[0]:.1f} at {mid_stance[1]:.0f} %, {180 - swing_bump[0]:.1f} at {swing_bump[1]:.0f} %",
         "match": "yes" if double_bump else "no"},
        {"quantity": "stride time", "thesis": "not stated (Figure 12 spans about 2 s)", "ours": f"{cycle.stride_s:.3f}",
         "unit": "s", "note": "the controllers time-scale the cycle to their own frequency"},
        {"quantity": f"{ref} hip range", "thesis": "not stated", "ours": f"{cycle.angles[hip].min():.1f} .. {cycle.angles[hip].max():.1f}",
         "unit": "deg"},
    ]),
)
log("done")
