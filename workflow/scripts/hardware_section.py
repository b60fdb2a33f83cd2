"""Rule hardware_compare: plan vs ADC per mode (the thesis' plots), link statistics, calibration
(the section's rows and text: cpg.protocols.hardware_report)."""

import json
from pathlib import Path

import yaml

from cpg.hardware.compare import compare_runs, plot_comparison, three_way_parts
from cpg.hardware.robot_report import parts as robot_parts
from cpg.pipeline import setup
from cpg.plots.one_period import plot_one_period
from cpg.protocols import hardware_report as hw
from cpg.record import read_mcap
from cpg.reporting import comparison_table, figure, html_table, write_section

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["hardware"]
modes = list(cfg["modes"])
summary, joint_rows, link_rows = {"port": cfg["port"], "modes": {}}, [], []
for mode, plan, run, png in zip(modes, smk.input.plans, smk.input.runs, smk.output.figures):
    c = compare_runs(plan, Path(run).parent)
    plot_comparison(plan, Path(run).parent, png, title=f"{mode} mode on {cfg['port']}")
    summary["modes"][mode] = c.to_dict()
    joint_rows += hw.joint_rows(mode, c)
    link_rows.append(hw.link_row(mode, c))
    log(f"{mode}: {c.samples} samples, lost {c.lost}, rate {c.rate_hz}")
parts, cal = [hw.introduction(cfg["port"], cfg["duration_s"])], None
if smk.input.calibration:
    cal = yaml.safe_load(Path(smk.input.calibration[0]).read_text())
    summary["calibration"] = cal
    parts += hw.calibration_parts(cal, cfg["virtual"]["calibration_error"] if cfg["port"] in ("virtual", "qemu") else {})
comparison = hw.comparison_rows(summary["modes"].get("cpg"), cal)
parts += [comparison_table(comparison)] if comparison else []
parts += [html_table(joint_rows, caption="Plan vs measured angle per joint"), html_table(link_rows, caption="Link: samples, losses and timing")]
parts += [figure(png, f"{mode} {hw.FIGURE_CAPTION}") for mode, png in zip(modes, smk.output.figures)]
if smk.output.one_period:  # plan, physics and robot of the CPG mode's controller over one period
    runs = {"plan": smk.input.plans[modes.index("cpg")], "physics": smk.input.physics[0], "robot": smk.input.runs[modes.index("cpg")]}
    summary["one_period_s"] = plot_one_period({k: (r.joints.t, r.joints.values) for k, r in
                                               ((k, read_mcap(p)) for k, p in runs.items())}, smk.output.one_period[0])
    parts.append(figure(smk.output.one_period[0], hw.one_period_caption(summary["one_period_s"])))
closed_loop_runs = {port: Path(s).parent for port, s in zip(cfg["closed_loop"]["ports"], smk.input.closed_loop)}
parts += [html_table(rows, caption=cap) for rows, cap in robot_parts(Path(smk.input.retune).parent, smk.input.faults, closed_loop_runs,
                                                                     cfg["closed_loop"]["controller"])]
parts += [html_table(rows, caption=cap) for rows, cap in three_way_parts(smk.input.three_csv, smk.input.three_knee)]
parts.append(figure(smk.input.three_figure, "One period of Figure 45's controller: plan (commands), physics and virtual RedBot (measured)"))
write_section(smk.output.section, "hardware", "Hardware runs: plan against the robot's potentiometers", *parts)
Path(smk.output.summary).write_text(json.dumps(summary, indent=1, default=float))
