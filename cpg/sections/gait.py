"""The gait stage's section rule (rule gait_ingest): the human gait time series -> the gait cycle
(`cpg.gait.ingest_gait`), its figure, summary.json and the report section (rows and text:
`cpg.protocols.gait_report`)."""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

from cpg import reporting as rp
from cpg.gait import ingest_gait, write_cycle
from cpg.plots.gait import plot_cycle
from cpg.protocols.gait_report import section_parts, summary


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
