"""The controller checks' section rule (rule controller_checks, docs/controller.md): every written controller checked
and measured (`cpg.protocols.controller_checks.check_controller`), checks.json, and the report section: the checks
as three tables, the thesis-vs-ours rows (the thesis has no numbers here) and the text.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

import pandas as pd

from cpg import reporting as rp
from cpg.model.controller import load_controller
from cpg.protocols.controller_checks import check_controller
from cpg.reporting import write_section


def precision_row(path: str, c: Mapping, h: float) -> dict:
    """float32 against float64: spike agreement, first divergence (s), angle and frequency errors."""
    p = c["precision_float32"]
    return {"controller": path, "neurons": c["neurons"], "spikes (float64)": p["reference_spikes"],
            "exact": p["exact"], "within 1 step": p["within_1"], "within 2 steps": p["within_2"],
            "first divergence (s)": None if p["first_divergence_step"] is None else p["first_divergence_step"] * h,
            "max error (deg)": p["max_angle_error_deg"], "RMS error (deg)": p["rms_angle_error_deg"],
            "frequency error": p["frequency_error"]}


def startup_row(path: str, c: Mapping) -> dict:
    """The start-up policy's clamps, warm (the file's state) and cold (from rest)."""
    s = c["startup"]
    return {"controller": path, "policy": c["startup_policy"],
            "clamped, file's start-up": sum(s["warm_clamped"].values()),
            "largest cut (deg)": s["warm_max_clip_deg"],
            "clamped, cold start": sum(s["cold_clamped"].values()),
            "largest cut, cold (deg)": s["cold_max_clip_deg"],
            "outside range, cold start": sum(s["cold_outside_range"].values()),
            "cold start settles after (s)": s["cold_settling_s"]}


def table_rows(path: str, c: Mapping) -> list[dict]:
    """Each written table of the controller: rows, commands outside the limits, difference from an instance."""
    return [{"table": name, "controller": path, "rows": t["rows"], "outside limits": t["outside_limits"],
             "max |table - instance| (deg)": t["max_deviation_deg"]} for name, t in c["tables"].items()]


def section_parts(checks: Mapping[str, Mapping], steps_s: Mapping[str, float], cfg: Mapping) -> list[str]:
    """The section's parts from the checks per controller path, each controller's step h (s) and the
    config's controller section."""
    rows = [precision_row(path, c, steps_s[path]) for path, c in checks.items()]
    startup = [startup_row(path, c) for path, c in checks.items()]
    tables = [row for path, c in checks.items() for row in table_rows(path, c)]
    # the thesis has no numbers for these (its controllers ran in one program each): this project's own checks
    comparison = rp.comparison_table([
        {"quantity": "float32 against float64, worst angle error of any controller", "thesis": "–",
         "ours": max(r["max error (deg)"] for r in rows), "unit": "deg"},
        {"quantity": "written tables against a fresh instance of their controller file, worst difference",
         "thesis": "–", "ours": max(r["max |table - instance| (deg)"] for r in tables), "unit": "deg"},
        {"quantity": "commands outside the joint limits in the written tables", "thesis": "–",
         "ours": sum(r["outside limits"] for r in tables)},
    ], caption="Thesis vs this project (the thesis gives no numbers: this project's own checks)")
    return [
        comparison,
        rp.paragraph(f"Every controller file the pipeline writes runs tick by tick ({1000 * cfg['servo_tick_s']:g} ms) "
                     f"with frozen calibration. Float32 (every operation in single precision, as a firmware would) "
                     f"against float64 over {cfg['precision_check_s']:g} s from the file's start-up state:"),
        rp.html_table(rows, caption="float32 vs float64 (spike agreement as fractions of the float64 spikes)", digits=6),
        rp.paragraph(f"Start-up: a warm controller starts from the state recorded {cfg['warm_start_periods']:g} periods after "
                     f"rest, so its first command is on the steady trajectory; a cold start (from rest) is shown for "
                     f"comparison over {cfg['startup_check_s']:g} s. Commands are clamped to the joint limits "
                     f"(hip {cfg['joint_limits_deg']['hip']}, knee {cfg['joint_limits_deg']['knee']} deg, widened where the "
                     f"design range needs it) and every clamp is counted."),
        rp.html_table(startup, caption="Start-up policy: clamped commands and time outside the calibrated range"),
        rp.html_table(tables, caption="Written tables: commands outside the joint limits, and the largest difference "
                                      "from a fresh instance of the controller file (0 = reproduced exactly)", digits=3),
    ]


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
