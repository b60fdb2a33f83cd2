"""Fuzz test (hypothesis): controller files through the float64 backend, the fixed-point backend and
the firmware export never give a traceback, never leave output behind a refusal, and never
export firmware further than the tolerance from float64 (issue 27).

Each example is the half-centre fixture with one to three numbers scaled (x1e-3 .. x1e6, sign
flipped), replaced by edge values (tiny and huge magnitudes, zero, inf, nan, non-numbers) or deleted. Per file:

- the float32 and float64 exports' generated code is written or refused in one line;
- `cpg firmware export --number-format fixed` exits 0, 1 or 2; on an error stderr holds one or two
  lines without "Traceback" and the output directory was not created; on success the manifest's
  measured worst angle error against float64 is within the 1 deg default tolerance;
- `cpg angles` (numba float64) and, when the export was accepted, `cpg angles --backend c
  --number-format fixed` over a part of the range run: the fixed commands are within 1 deg of float64's
  (the export's promise, checked by an independent build and run).

Derandomised (the same inputs every run); few examples, since each accepted one compiles C twice.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpg.cli import main
from cpg.errors import UserError
from cpg.firmware.export import export
from cpg.model.controller import load_controller

ROOT = Path(__file__).resolve().parents[1]
BASE = yaml.safe_load((ROOT / "tests" / "data" / "firmware" / "half_centre_controller.yaml").read_text())
RANGE_RUN_S = 8.0
ANGLES_S = 4.0
FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

EDGE_NUMBERS = st.sampled_from([0, 0.0, -1.0, 1e-12, 1e-6, 1e-3, 0.5, 2.79, 300.0, 1e3, 1e6, 1e9, -4e12, 1e308,
                                -1e308, math.inf, -math.inf, math.nan])
ODD_VALUES = st.one_of(EDGE_NUMBERS, EDGE_NUMBERS.map(lambda x: -x if isinstance(x, float) else x),
                       st.floats(-1e6, 1e6), st.sampled_from([None, True, "abc", [], {}]))


def _number_paths(node, prefix=()):
    """Key paths of every number in the file (not the format tag or version)."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k not in ("format", "format_version"):
                yield from _number_paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _number_paths(v, prefix + (i,))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield prefix


@st.composite
def controller_files(draw) -> str:
    data = copy.deepcopy(BASE)
    numbers = list(_number_paths(data))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(numbers))
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        action = draw(st.sampled_from(["scale", "scale", "replace", "delete"]))
        if action == "delete" and isinstance(parent, dict):
            parent.pop(path[-1], None)
            numbers = list(_number_paths(data))
        elif action == "scale" and isinstance(parent[path[-1]], (int, float)) and not isinstance(parent[path[-1]], bool):
            # mostly still a valid controller: the backends and the export get to run
            parent[path[-1]] = parent[path[-1]] * draw(st.sampled_from([1e-3, 0.1, 0.5, 2.0, 10.0, 1e3, 1e6, -1.0]))
        else:
            parent[path[-1]] = draw(ODD_VALUES)
    return yaml.safe_dump(data, sort_keys=False)


def _cli(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(args)
    return code, err.getvalue()


def _refusal_is_clean(code: int, message: str, out: Path) -> None:
    assert code in (1, 2), (code, message)
    assert "Traceback" not in message and 1 <= message.count("\n") <= 2, message
    assert not out.exists(), message


def _float_exports(path: Path, tmp: Path) -> None:
    """The float formats' generated code (not built: the C compiler would double the test's time):
    written, or refused in one line."""
    try:
        ctl = load_controller(path)
    except UserError:
        return
    for fmt in ("float32", "float64"):
        try:
            export(ctl, fmt, tmp / fmt, range_duration_s=RANGE_RUN_S, measure=False)
        except UserError as exc:
            assert "\n" not in str(exc) and not (tmp / fmt).exists(), str(exc)
        else:
            assert (tmp / fmt / "generated" / "cpg_params.c").exists()


@FUZZ
@given(controller_files())
def test_controller_files_through_both_backends_and_the_export(text):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old_cache = os.environ.get("CPG_FIRMWARE_CACHE")
        os.environ["CPG_FIRMWARE_CACHE"] = str(tmp / "cache")
        try:
            path = tmp / "controller.yaml"
            path.write_text(text)
            fw = tmp / "fw"
            code, message = _cli(["firmware", "export", str(path), "--number-format", "fixed", "--out", str(fw),
                                  "--range-run", str(RANGE_RUN_S)])
            if code != 0:
                _refusal_is_clean(code, message, fw)
            else:
                agreement = json.loads((fw / "manifest.json").read_text())["float64_agreement"]
                assert agreement["max_angle_error_deg"] <= 1.0
            _float_exports(path, tmp)
            ref_out = tmp / "f64"
            ref_code, ref_message = _cli(["angles", str(path), "--duration", str(ANGLES_S), "--out", str(ref_out),
                                          "--no-record"])
            if ref_code != 0:
                _refusal_is_clean(ref_code, ref_message, ref_out)
                assert code != 0  # an export never accepts what the float64 backend refuses
                return
            if code != 0:
                return
            fixed_out = tmp / "fixed"
            fixed_code, fixed_message = _cli(["angles", str(path), "--duration", str(ANGLES_S), "--out",
                                              str(fixed_out), "--no-record", "--backend", "c", "--number-format", "fixed"])
            assert fixed_code == 0, fixed_message
            ref = pd.read_csv(ref_out / "angles.csv")
            fixed = pd.read_csv(fixed_out / "angles.csv")
            cols = [c for c in ref.columns if c.endswith("_deg")]
            assert np.abs(fixed[cols].to_numpy() - ref[cols].to_numpy()).max() <= 1.0
        finally:
            if old_cache is None:
                os.environ.pop("CPG_FIRMWARE_CACHE", None)
            else:
                os.environ["CPG_FIRMWARE_CACHE"] = old_cache
