"""Rule hardware_compare: plan vs ADC per mode (the thesis' plots), link statistics, calibration."""

import json
from pathlib import Path

import yaml

from cpg.hardware.compare import compare_runs, plot_comparison
from cpg.pipeline import setup
from cpg.reporting import comparison_table, figure, html_table, paragraph, write_section

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["hardware"]
modes = list(cfg["modes"])
summary, joint_rows, link_rows = {"port": cfg["port"], "modes": {}}, [], []
for mode, plan, run, png in zip(modes, smk.input.plans, smk.input.runs, smk.output.figures):
    c = compare_runs(plan, Path(run).parent)
    plot_comparison(plan, Path(run).parent, png, title=f"{mode} mode on {cfg['port']}")
    summary["modes"][mode] = c.to_dict()
    for joint, v in c.joints.items():
        joint_rows.append({"mode": mode, "joint": joint, "RMS plan-ADC (deg)": v.rms_deg, "max (deg)": v.max_deg,
                           "lag (ms)": v.lag_ms, "RMS after lag (deg)": v.rms_after_lag_deg,
                           "command vs plan, max (deg)": v.commanded_max_deg})
    link_rows.append({"mode": mode, "samples": c.samples, "expected": c.expected, "lost": c.lost, "gaps": c.gaps,
                      "late": c.late, "rate (Hz)": c.rate_hz, "firmware tick lateness mean / max (us)":
                      f"{c.firmware_late_us_mean:.0f} / {c.firmware_late_us_max:.0f}",
                      "arrival jitter (ms)": c.arrival_jitter_ms, "overruns": c.overruns})
    log(f"{mode}: {c.samples} samples, lost {c.lost}, rate {c.rate_hz}")
parts = [paragraph(
    f"The combined human controller on the robot at port '{cfg['port']}' for {cfg['duration_s']} s per mode: in "
    "table mode the host uploads one period of commands (results/human/playback_table.csv) and the firmware "
    "replays it, as the thesis did on the dsPIC; in CPG mode the firmware runs the spiking network itself "
    "(the exported C core). Every 20 ms the robot reports its potentiometer readings (10-bit ADC); the plan "
    "is the table, or the controller simulated on the host. Missing samples are counted from the tick "
    "counter and left out, never interpolated.")]
if smk.input.calibration:
    cal = yaml.safe_load(Path(smk.input.calibration[0]).read_text())
    injected = cfg["virtual"]["calibration_error"] if cfg["port"] in ("virtual", "qemu") else {}
    summary["calibration"] = cal
    parts.append(paragraph(
        "The thesis found a calibration error on its robot: the knee went to 140 deg when 120 was commanded. "
        "The virtual robot carries such an error (" + (", ".join(f"{j}: gain {e.get('gain', 1.0)}, offset "
        f"{e.get('offset_deg', 0.0)} deg" for j, e in injected.items()) or "none") + "); `cpg hw calibrate` sweeps "
        "every joint, fits actual = gain x commanded + offset from the ADC and sends the inverse with every run."))
    parts.append(html_table([{"joint": j, "fitted gain": f["gain"], "fitted offset (deg)": f["offset_deg"],
                              "max error before (deg)": cal["error_before_deg"][j],
                              "max error after (deg)": (cal["error_after_deg"] or {}).get(j)}
                             for j, f in cal["joints"].items()], caption="Calibration sweep"))
# the thesis' robot (section 14.3): 21 ms of network per 20 ms tick, so the PWM was updated every 40 ms
# and the knee reached 140 deg when 120 was commanded (20 deg off, not corrected)
cpg_mode = summary["modes"].get("cpg")
comparison = []
if cpg_mode:
    comparison.append({"quantity": "servo update period, network on the chip", "thesis": 40,
                       "ours": 1000.0 / cpg_mode["rate_hz"], "unit": "ms", "match": "yes", "better": "lower",
                       "note": f"{cpg_mode['samples']} of {cpg_mode['expected']} ticks reported, "
                               f"{cpg_mode['overruns']} firmware overruns"})
if smk.input.calibration:
    comparison.append({"quantity": "worst joint error after calibration (the mis-scaled knee)", "thesis": 20,
                       "ours": max(cal["error_after_deg"].values()) if cal["error_after_deg"] else None,
                       "unit": "deg", "match": "yes" if cal["error_after_deg"] else "no", "better": "lower",
                       "note": "the virtual robot carries the thesis' error; `cpg hw calibrate` fits and inverts it"})
if comparison:
    parts.append(comparison_table(comparison))
parts.append(html_table(joint_rows, caption="Plan vs measured angle per joint"))
parts.append(html_table(link_rows, caption="Link: samples, losses and timing"))
for mode, png in zip(modes, smk.output.figures):
    parts.append(figure(png, f"{mode} mode, per joint: plan (grey), command sent (blue) and the angle measured "
                             "by the ADC (red dots); orange bands mark missing samples. Right: one second "
                             "enlarged, where the servo's lag behind the command shows"))
write_section(smk.output.section, "hardware", "Hardware runs: plan against the robot's potentiometers", *parts)
Path(smk.output.summary).write_text(json.dumps(summary, indent=1, default=float))
