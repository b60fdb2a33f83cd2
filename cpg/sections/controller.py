"""The controller checks' section rule (rule controller_checks, docs/controller.md): every written controller checked
and measured (`cpg.protocols.controller_checks`), checks.json and the report section (its rows and text:
`cpg.protocols.controller_checks_report`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

import pandas as pd

from cpg.model.controller import load_controller
from cpg.protocols.controller_checks import check_controller
from cpg.protocols.controller_checks_report import section_parts
from cpg.reporting import write_section


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Check the human controller (with its tables) and every Canonical application controller (with its CSV) of the
    rule's inputs `inp`; write `out["summary"]` and `out["section"]`."""
    cfg = config["controller"]
    files = {Path(inp["human"]): {Path(p).name: p for p in inp["human_tables"]}}
    for f, csv in zip(config["canonical"]["frequencies_hz"], inp["canonical_tables"], strict=True):
        files[Path(inp["canonical_dir"]) / f"{f:g}hz.yaml"] = {Path(csv).name: csv}
    checks, steps_s = {}, {}
    for path, tables in files.items():
        ctl = load_controller(path)
        checks[str(path)] = check_controller(ctl, {name: pd.read_csv(csv).to_dict("series") for name, csv in tables.items()},
                                             float(cfg["precision_check_s"]), float(cfg["startup_check_s"]))
        steps_s[str(path)] = ctl.network.h
        p = checks[str(path)]["precision_float32"]
        log(f"{path}: float32 max {p['max_angle_error_deg']:.3g} deg, rms {p['rms_angle_error_deg']:.3g} deg, "
            f"spikes exact {p['exact']:.4f}")
    with open(out["summary"], "w") as fh:
        json.dump(checks, fh, indent=1)
    write_section(out["section"], "controller", "Controllers: one description, every backend (docs/controller.md)",
                  *section_parts(checks, steps_s, cfg))
    log("done")
