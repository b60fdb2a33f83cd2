"""Saturation as the fixed-point core's defined behaviour for v, G and the filter state (issue 27).

The formats of v and G come from a range run with headroom, not from a proof; a state the range
run never reached must saturate at the int32 ends, never wrap (firmware/core/cpg_fixed.h). Here
a neuron's v format is chosen too small on purpose (more fraction bits than its range allows):
its v then sits at the format's end, equal to float64's v clamped to the format's range, bit
for bit what the Python model of the saturating step gives, and the state's counter counts every
saturation. The same export runs on the Cortex-M3 (QEMU) and the AVR (simavr, whose network
update is assembly) with the host's commands, on a network where the saturated neuron's spikes
drive the readout. The unit-level check of every saturation point of the AVR's step against the
Python model is tests/test_firmware_avr.py.
"""

from __future__ import annotations

import importlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from cpg.firmware import fixed as fx
from cpg.firmware.ctypes_backend import CInstance
from cpg.model.controller import load_controller
from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
HALF_CENTRE = ROOT / "tests" / "data" / "firmware" / "half_centre_controller.yaml"
fw_export = importlib.import_module("cpg.firmware.export")
V_FRAC = 28  # CPG1's forced v format: |v| < 8


def _controller(tmp_path: Path, name: str, change) -> Path:
    data = yaml.safe_load(HALF_CENTRE.read_text())
    change(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_controller(path)


def _force_cpg1_v_format(monkeypatch):
    """choose_scales as the export calls it, with CPG1's v format replaced by Q28."""
    chosen = {}

    def choose(controller, ranges, settings):
        scales = real(controller, ranges, settings)
        chosen["range_frac"] = scales.v_frac[0]
        return replace(scales, v_frac=[V_FRAC] + scales.v_frac[1:])

    real = fx.choose_scales
    monkeypatch.setattr(fw_export.fx, "choose_scales", choose)
    return chosen


def _isolated_sink(data):
    """CPG1 without inputs, pulled towards v = a / b = -50 (it never fires: G stays 0); one update per tick."""
    data["servo_tick_s"] = data["network"]["h"]
    data["network"]["connections"] = [c for c in data["network"]["connections"] if c["target"] != "CPG1"]
    data["network"]["neurons"][0].update(a=-1000.0, d=-0.1)


def test_v_beyond_its_format_saturates_and_equals_float64_clamped(tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    chosen = _force_cpg1_v_format(monkeypatch)
    ctl = _controller(tmp_path, "sink", _isolated_sink)
    ticks = 60
    fixed = CInstance(ctl, "fixed")
    assert chosen["range_frac"] < V_FRAC - 2  # the range run would have chosen a format holding -50
    ref = make_instance(ctl, backend="reference")
    v_fixed, v_ref, sat = [], [], []
    for _ in range(ticks):
        fixed.run(1)
        ref.run(1)
        v_fixed.append(fixed.state().v[0])
        v_ref.append(ref.state().v[0])
        sat.append(fixed.saturations())
    v_fixed, v_ref = np.array(v_fixed), np.array(v_ref)
    lo, hi = -(2**31) / 2**V_FRAC, (2**31 - 1) / 2**V_FRAC
    assert v_ref.min() < 5 * lo  # float64 goes far past the format
    np.testing.assert_allclose(v_fixed, np.clip(v_ref, lo, hi), rtol=0, atol=1e-5)
    assert (v_fixed >= lo).all() and v_fixed[-1] == lo  # at the end, never wrapped to positive

    # the plain-Python model of the saturating step (G = 0: no spikes, no input), bit for bit
    h, a, b = ctl.network.h, -1000.0, 20.0
    hb = fx.q(h * b, fx.FZ)
    k = {"ha": fx.q(h * a, V_FRAC), "hb": hb, "w0": fx.rk4_w(hb)}
    ops, v, model, counts = fx.Saturating(), 0, [], []
    for _ in range(ticks):
        v, _g = fx.neuron_step(k, v, 0, 0, ops)
        model.append(v)
        counts.append(ops.events)
    assert [round(x * 2**V_FRAC) for x in v_fixed] == model
    assert sat == counts and 0 < sat[-1] < ticks  # once per update from the first saturated one
    assert sat[-1] == sum(m == -(2**31) for m in model)


def _force_g_formats_finer(monkeypatch, bits: int):
    """choose_scales as the export calls it, with every neuron's G format `bits` finer than its range allows."""
    real = fx.choose_scales

    def choose(controller, ranges, settings):
        scales = real(controller, ranges, settings)
        return replace(scales, g_frac=[f + bits for f in scales.g_frac])

    monkeypatch.setattr(fw_export.fx, "choose_scales", choose)


def test_saturated_state_gives_the_same_commands_on_every_target(tmp_path, monkeypatch):
    """Host, Cortex-M3 and AVR (its network update in assembly) compute the same commands while the
    half-centre's G saturates at spike after spike (its G format 8x too fine: G ends at 1.2e-4, the
    range run reaches 1.6e-4), which changes when the neurons switch and so the hip's command."""
    import pandas as pd

    from cpg.firmware import build

    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    _force_g_formats_finer(monkeypatch, 3)
    ctl = load_controller(HALF_CENTRE)
    ticks = 400  # 8 s
    host = CInstance(ctl, "fixed")
    run = host.run(ticks)
    ref = make_instance(ctl, backend="reference").run(ticks)
    assert host.saturations() > 10 and run.raster.sum() > 20
    assert not np.array_equal(run.raster, ref.raster)  # saturation changed the run (a wrapped G would too)
    d = tmp_path / "fw"
    exported = fw_export.export(ctl, "fixed", d, range_duration_s=20.0, tolerance_deg=None)
    # the export's measurement reports it (manifest and the printed line)
    assert exported.manifest["float64_agreement"]["saturations"] > 100
    assert "saturations of v, G or the filter state" in exported.measured.describe("fixed")
    for target in ("host", "cortex-m3", "avr"):
        build.make(d, target, BENCH_TICKS=ticks)
    build.run_host(d, ticks, tmp_path / "angles.csv", tmp_path / "spikes.csv")
    angles = pd.read_csv(tmp_path / "angles.csv")
    cmd = angles[[f"{j}_deg" for j in ctl.joint_names]].to_numpy()
    np.testing.assert_array_equal(cmd, run.commands_deg)
    expected = build.host_checksum(np.round(cmd * 65536).astype(np.int64))
    for result in (build.run_cortex_m3(d), build.run_avr(d)):
        assert result.ticks == ticks and result.checksum == expected, result.target
        assert result.saturations == host.saturations(), result.target  # the chip's own counter


@pytest.mark.parametrize("v,e,want", [
    (2**31 - 10, 2**30, 2**31 - 1), (-(2**31) + 10, -(2**30), -(2**31)), (5, 7, None)])
def test_the_python_model_saturates_where_int32_would_wrap(v, e, want):
    """The model's own arithmetic: v + e P(z) clamps at the int32 ends (G = 0, h b = 0: P = 1)."""
    ops = fx.Saturating()
    vn, gn = fx.neuron_step({"ha": e, "hb": 0, "w0": 0}, v, 0, 0, ops)
    assert gn == 0
    if want is None:
        assert (vn, ops.events) == (v + e, 0)
    else:
        assert (vn, ops.events) == (want, 1)


def test_the_stock_human_controller_never_saturates(tmp_path, monkeypatch):
    """Saturation is for states the range run never saw: the evolved human controller's fixed build runs
    60 s without one (its commands and spikes are those of the wrapping core: docs/firmware.md)."""
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    ctl = load_controller(ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml")
    inst = CInstance(ctl, "fixed")
    run = inst.run(3000)
    assert run.raster.sum() > 10000 and inst.saturations() == 0
