"""Rule gait_ingest: human gait time series -> results/gait/cycle.csv, figure, summary, report section
(`cpg.gait.ingest_gait`, `cpg.protocols.gait_report`)."""

import json

from cpg import reporting as rp
from cpg.gait import ingest_gait, write_cycle
from cpg.pipeline import setup
from cpg.plots.gait import plot_cycle
from cpg.protocols.gait_report import section_parts, summary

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
with open(out.summary, "w") as f:
    json.dump(summary(ingest, cfg, smk.input.series, smk.input.events), f, indent=2)
log(f"cycle {cycle.stride_s:.4f} s, {len(cycle.phase)} samples; seam drift removed: "
    + ", ".join(f"{c} {d:+.3f} deg" for c, d in ingest.seam_drift_deg.items()))
rp.write_section(out.section, "gait", "Human gait data", *section_parts(ingest, cfg, smk.input.series, out.figure))
log("done")
