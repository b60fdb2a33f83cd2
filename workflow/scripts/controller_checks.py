"""Rule controller_checks: every written controller checked and measured (cpg.protocols.controller_checks)."""

import json
from pathlib import Path

import pandas as pd

from cpg.protocols.controller_checks import check_controller
from cpg.model.controller import load_controller
from cpg.pipeline import setup
from cpg.reporting import comparison_table, html_table, paragraph, write_section

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["controller"]
files = {Path(smk.input.human): {Path(p).name: p for p in smk.input.human_tables}}
for f, csv in zip(smk.config["canonical"]["frequencies_hz"], smk.input.canonical_tables, strict=True):
    files[Path(smk.input.canonical_dir) / f"{f:g}hz.yaml"] = {Path(csv).name: csv}
checks = {}
for path, tables in files.items():
    ctl = load_controller(path)
    checks[str(path)] = check_controller(ctl, {name: pd.read_csv(csv).to_dict("series") for name, csv in tables.items()},
                                         float(cfg["precision_check_s"]), float(cfg["startup_check_s"]))
    p = checks[str(path)]["precision_float32"]
    log(f"{path}: float32 max {p['max_angle_error_deg']:.3g} deg, rms {p['rms_angle_error_deg']:.3g} deg, "
        f"spikes exact {p['exact']:.4f}")
with open(smk.output.summary, "w") as fh:
    json.dump(checks, fh, indent=1)

rows, startup_rows, table_rows = [], [], []
for path, c in checks.items():
    p, s = c["precision_float32"], c["startup"]
    rows.append({"controller": path, "neurons": c["neurons"], "spikes (float64)": p["reference_spikes"],
                 "exact": p["exact"], "within 1 step": p["within_1"], "within 2 steps": p["within_2"],
                 "first divergence (s)": None if p["first_divergence_step"] is None
                 else p["first_divergence_step"] * load_controller(path).network.h,
                 "max error (deg)": p["max_angle_error_deg"], "RMS error (deg)": p["rms_angle_error_deg"],
                 "frequency error": p["frequency_error"]})
    startup_rows.append({"controller": path, "policy": c["startup_policy"],
                         "clamped, file's start-up": sum(s["warm_clamped"].values()),
                         "largest cut (deg)": s["warm_max_clip_deg"],
                         "clamped, cold start": sum(s["cold_clamped"].values()),
                         "largest cut, cold (deg)": s["cold_max_clip_deg"],
                         "outside range, cold start": sum(s["cold_outside_range"].values()),
                         "cold start settles after (s)": s["cold_settling_s"]})
    for name, t in c["tables"].items():
        table_rows.append({"table": name, "controller": path, "rows": t["rows"], "outside limits": t["outside_limits"],
                           "max |table - instance| (deg)": t["max_deviation_deg"]})
# the thesis has no numbers for these (its controllers ran in one program each): this project's own checks
comparison = comparison_table([
    {"quantity": "float32 against float64, worst angle error of any controller", "thesis": "–",
     "ours": max(r["max error (deg)"] for r in rows), "unit": "deg"},
    {"quantity": "written tables against a fresh instance of their controller file, worst difference",
     "thesis": "–", "ours": max(r["max |table - instance| (deg)"] for r in table_rows), "unit": "deg"},
    {"quantity": "commands outside the joint limits in the written tables", "thesis": "–",
     "ours": sum(r["outside limits"] for r in table_rows)},
], caption="Thesis vs this project (the thesis gives no numbers: this project's own checks)")
write_section(
    smk.output.section, "controller", "Controllers: one description, every backend (docs/controller.md)",
    comparison,
    paragraph(f"Every controller file the pipeline writes runs tick by tick ({1000 * cfg['servo_tick_s']:g} ms) "
              f"with frozen calibration. Float32 (every operation in single precision, as a firmware would) "
              f"against float64 over {cfg['precision_check_s']:g} s from the file's start-up state:"),
    html_table(rows, caption="float32 vs float64 (spike agreement as fractions of the float64 spikes)", digits=6),
    paragraph(f"Start-up: a warm controller starts from the state recorded {cfg['warm_start_periods']:g} periods after "
              f"rest, so its first command is on the steady trajectory; a cold start (from rest) is shown for "
              f"comparison over {cfg['startup_check_s']:g} s. Commands are clamped to the joint limits "
              f"(hip {cfg['joint_limits_deg']['hip']}, knee {cfg['joint_limits_deg']['knee']} deg, widened where the "
              f"design range needs it) and every clamp is counted."),
    html_table(startup_rows, caption="Start-up policy: clamped commands and time outside the calibrated range"),
    html_table(table_rows, caption="Written tables: commands outside the joint limits, and the largest difference "
                                   "from a fresh instance of the controller file (0 = reproduced exactly)", digits=3),
)
log("done")
