"""Rule hardware_compare_three: plan, physics-only run and virtual-RedBot run of one controller by the standard
topics (cpg.hardware.compare.three_way), and Figure 45's mis-scaled knee through the link (knee_fault_link_effect)."""

import json
from pathlib import Path

from cpg.hardware.compare import hip_heights, knee_fault_link_effect, one_period_runs, three_way, write_three_way
from cpg.pipeline import setup
from cpg.plots.one_period import plot_one_period

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
phys = smk.config["physics"]
i, o = smk.input, smk.output
rows = three_way(i.plan, i.physics, i.robot, debounce_s=phys["verdict"]["debounce_s"], settle_s=phys["settle_s"],
                 hip_heights=hip_heights(i.physics, i.robot), fall_hip_height_m=phys["fall_hip_height_m"])
write_three_way(rows, o.csv, o.md)
periods = plot_one_period(one_period_runs(i.plan, i.physics, i.robot), o.figure, title="one period: plan (commands), physics and robot (measured)")
effect = knee_fault_link_effect(i.faulty, i.robot, clearance_m=phys["verdict"]["swing_clearance_m"],
                                debounce_s=phys["verdict"]["debounce_s"], settle_s=phys["settle_s"])
Path(o.knee_fault).write_text(json.dumps({"effect": effect, "knee_fault": phys["validation"]["knee_fault"], "periods_s": periods}, indent=1))
log(f"three-way: {len(rows)} rows; periods {periods}; knee fault through the link: {effect}")
