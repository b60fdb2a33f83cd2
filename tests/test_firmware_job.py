"""The pipeline's firmware job (rule firmware_check): export, builds and checks of one controller in one process.

They were two jobs (firmware_export, then firmware_check in a fresh process reading the exports). The merged job
must give the same checks and the same recorded C run as the two-step path: here the second step runs on a
controller reloaded from its file over an export written by a separate call, as the old second job did. The
identity of the whole outputs (checks.json, angles.csv, every export file, MCAP bytes, .rrd data) on two pipeline
controllers is in docs/firmware.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from cpg.firmware.checks import check_controller, export_and_build, firmware_run
from cpg.model.controller import load_controller

ROOT = Path(__file__).resolve().parents[1]
HALF_CENTRE = ROOT / "tests" / "data" / "firmware" / "half_centre_controller.yaml"


def _cfg() -> dict:
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["firmware"]
    # host only (the emulators belong to their own tests); a short equivalence run: the path is what is tested
    return {**cfg, "pins": str(ROOT / cfg["pins"]), "targets": ["host"], "formats": ["fixed", "float64"],
            "equivalence_s": 2.0, "plot_s": 1.0}


def _job(ctl, out: Path, cfg: dict, reload: bool):
    for fmt in cfg["formats"]:
        export_and_build(ctl, fmt, out / fmt, cfg, HALF_CENTRE)
    if reload:  # the old second job: a fresh controller object read from the file
        ctl = load_controller(HALF_CENTRE)
    return check_controller(ctl, {fmt: out / fmt for fmt in cfg["formats"]}, cfg)


def test_one_job_equals_export_then_check(tmp_path):
    cfg = _cfg()
    ctl = load_controller(HALF_CENTRE)
    merged, merged_table, merged_run = _job(ctl, tmp_path / "merged", cfg, reload=False)
    two, two_table, two_run = _job(load_controller(HALF_CENTRE), tmp_path / "two", cfg, reload=True)
    dump = lambda checks: json.dumps(checks, indent=1, default=float)  # noqa: E731 (as the job writes checks.json; NaN == NaN)
    assert dump(merged) == dump(two)
    assert merged_table.equals(two_table)
    assert merged["formats"]["float64"]["bit_identical"]  # the check ran for real: float64 C equals Python
    assert merged["formats"]["fixed"]["agreement"]["test_spikes"] > 0 and merged_run is not None
    for a, b in zip(merged_run, two_run, strict=True):
        np.testing.assert_array_equal(a, b)
    for name in ("Makefile", "generated/cpg_params.c", "generated/cpg_params.h", "status.json"):
        for fmt in cfg["formats"]:
            assert (tmp_path / "merged" / fmt / name).read_bytes() == (tmp_path / "two" / fmt / name).read_bytes()


def test_firmware_run_holds_the_c_run_or_is_empty():
    ctl = load_controller(HALF_CENTRE)
    raster = np.zeros((3 * ctl.steps_per_tick, ctl.network.n), dtype=np.uint8)
    raster[5, 0] = 1
    commands = np.arange(3 * len(ctl.joints), dtype=float).reshape(3, len(ctl.joints))
    run = firmware_run(ctl, (raster, commands))
    np.testing.assert_array_equal(run.raster, raster)
    np.testing.assert_array_equal(run.commands_deg, commands)
    empty = firmware_run(ctl, None)
    assert empty.raster.shape == (ctl.steps_per_tick, ctl.network.n) and not empty.raster.any()
    assert empty.commands_deg.shape == (1, len(ctl.joints))
