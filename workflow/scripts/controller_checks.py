"""Rule controller_checks: every written controller checked and measured (cpg.protocols.controller_checks),
its report section (cpg.protocols.controller_checks_report)."""

import json
from pathlib import Path

import pandas as pd

from cpg.model.controller import load_controller
from cpg.pipeline import setup
from cpg.protocols.controller_checks import check_controller
from cpg.protocols.controller_checks_report import section_parts
from cpg.reporting import write_section

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["controller"]
files = {Path(smk.input.human): {Path(p).name: p for p in smk.input.human_tables}}
for f, csv in zip(smk.config["canonical"]["frequencies_hz"], smk.input.canonical_tables, strict=True):
    files[Path(smk.input.canonical_dir) / f"{f:g}hz.yaml"] = {Path(csv).name: csv}
checks, steps_s = {}, {}
for path, tables in files.items():
    ctl = load_controller(path)
    checks[str(path)] = check_controller(ctl, {name: pd.read_csv(csv).to_dict("series") for name, csv in tables.items()},
                                         float(cfg["precision_check_s"]), float(cfg["startup_check_s"]))
    steps_s[str(path)] = ctl.network.h
    p = checks[str(path)]["precision_float32"]
    log(f"{path}: float32 max {p['max_angle_error_deg']:.3g} deg, rms {p['rms_angle_error_deg']:.3g} deg, "
        f"spikes exact {p['exact']:.4f}")
with open(smk.output.summary, "w") as fh:
    json.dump(checks, fh, indent=1)
write_section(smk.output.section, "controller", "Controllers: one description, every backend (docs/controller.md)",
              *section_parts(checks, steps_s, cfg))
log("done")
