"""Firmware export: the generated C builds everywhere, equals the Python reference, fits, and
keeps float out of the fixed-point tick path.

Controllers: tests/data/firmware/ (the table04 half-centre with an adaptive filter and a
clamping limit, cold start; the evolved 16-neuron two-leg human controller, warm start).
The Python side is `cpg.sim.reference` (plain Python, written apart from the C core).
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.cli import main
from cpg.errors import UserError
from cpg.firmware import build, export
from cpg.firmware.compare import agreement
from cpg.firmware.ctypes_backend import CInstance
from cpg.model.controller import load_controller, save_controller
from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "firmware"
HUMAN = DATA / "human_combined_controller.yaml"
HALF_CENTRE = DATA / "half_centre_controller.yaml"
FIRMWARE = ROOT / "firmware"


@pytest.fixture(scope="module")
def human():
    return load_controller(HUMAN)


@pytest.fixture(scope="module")
def exported(tmp_path_factory, human):
    """The human controller exported in every format and built for every target."""
    root = tmp_path_factory.mktemp("fw")
    out = {}
    targets = {"fixed": ("host", "cortex-m3", "avr"), "float32": ("cortex-m3", "avr"), "float64": ("host",)}
    for fmt, names in targets.items():
        d = root / fmt
        export(human, fmt, d, source=HUMAN, range_duration_s=20.0, tolerance_deg=None)  # float32 is 3 deg off
        for target in names:
            build.make(d, target, BENCH_TICKS=12)  # -Wall -Wextra -Werror -pedantic (the Makefile's flags)
        out[fmt] = d
    return out


@pytest.fixture(scope="module")
def reference_run(human):
    return make_instance(human, backend="reference").run(250)


def _host_run(d: Path, ticks: int, tmp: Path):
    angles, spikes = tmp / f"{d.name}_angles.csv", tmp / f"{d.name}_spikes.csv"
    build.run_host(d, ticks, angles, spikes)
    return pd.read_csv(angles), pd.read_csv(spikes)


def _raster(spikes: pd.DataFrame, names: list[str], n_steps: int) -> np.ndarray:
    """The host program's spikes.csv (run-relative update, neuron name) as a raster."""
    r = np.zeros((n_steps, len(names)), dtype=np.uint8)
    r[spikes.step.to_numpy(), spikes.neuron.map({n: i for i, n in enumerate(names)}).to_numpy()] = 1
    return r


def test_float64_host_build_equals_the_python_reference_bit_for_bit(exported, human, reference_run, tmp_path):
    angles, spikes = _host_run(exported["float64"], 250, tmp_path)
    assert list(angles.columns[:2]) == ["tick", "time_s"]
    cmd = angles[[f"{j}_deg" for j in human.joint_names]].to_numpy()
    np.testing.assert_array_equal(cmd, reference_run.commands_deg)  # %.17g round-trips doubles exactly
    np.testing.assert_array_equal(_raster(spikes, human.network.names, 2500), reference_run.raster)
    np.testing.assert_allclose(angles.time_s, reference_run.time_s, rtol=0, atol=1e-12)


def test_c_backend_behind_the_controller_interface(human, reference_run, tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path))
    inst = make_instance(human, backend="c")
    run = inst.run(250)
    np.testing.assert_array_equal(run.raster, reference_run.raster)
    np.testing.assert_array_equal(run.angles_deg, reference_run.angles_deg)
    np.testing.assert_array_equal(run.clamped, reference_run.clamped)
    # state() after the run equals the reference's; restore() continues identically
    ref = make_instance(human, backend="reference")
    ref.run(250)
    a, b = inst.state(), ref.state()
    assert a.step == b.step == human.initial_state().step + 2500
    for key in ("v", "g", "t_fire", "x", "y", "lasttime", "tspike"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    inst.reset()
    inst.restore(b)
    np.testing.assert_array_equal(inst.run(20).commands_deg, ref.run(20).commands_deg)


def test_float32_c_equals_the_float32_reference(human, tmp_path, monkeypatch):
    """Single precision: the C core repeats the reference's float32 operations exactly."""
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path))
    c = make_instance(human, backend="c", dtype="float32").run(100)
    r = make_instance(human, backend="reference", dtype="float32").run(100)
    np.testing.assert_array_equal(c.raster, r.raster)
    np.testing.assert_array_equal(c.commands_deg, r.commands_deg.astype(np.float64))


def test_fixed_point_meets_the_error_targets(exported, human, reference_run, tmp_path):
    angles, spikes = _host_run(exported["fixed"], 250, tmp_path)
    cmd = angles[[f"{j}_deg" for j in human.joint_names]].to_numpy()
    raster = _raster(spikes, human.network.names, 2500)
    agr = agreement(reference_run.raster, reference_run.commands_deg, raster, cmd, human.servo_tick_s)
    assert agr.within_2 >= 0.99
    assert agr.max_angle_error_deg <= 1.0 and agr.rms_angle_error_deg <= 0.25
    assert agr.frequency_error <= 1e-3
    assert agr.max_angle_error_deg > 0  # it is a different arithmetic: exactly 0 would mean it ran float


def test_fixed_point_is_integer_exact_on_every_target(exported, tmp_path):
    """Cortex-M3 (QEMU) and AVR (simavr, 16-bit int) compute the host's Q16 commands exactly."""
    angles, spikes = _host_run(exported["fixed"], 12, tmp_path)
    q16 = np.round(angles[[c for c in angles.columns if c.endswith("_deg")]].to_numpy() * 65536).astype(np.int64)
    expected = build.host_checksum(q16)
    for result in (build.run_cortex_m3(exported["fixed"]), build.run_avr(exported["fixed"])):
        assert result.ticks == 12
        assert result.checksum == expected, result.target
        assert result.spikes == len(spikes), result.target
        assert result.mean_per_tick > 0


def test_no_float_in_the_fixed_point_tick_path(exported):
    for target in ("cortex-m3", "avr"):
        assert build.float_symbols(exported["fixed"], target) == []
        # the check can fail: the float32 build of the same core needs soft-float helpers
        assert build.float_symbols(exported["float32"], target) != []
        # no libc either: only generated constants and compiler runtime helpers are undefined
        for sym in build.undefined_symbols(exported["fixed"], target):
            assert sym.startswith(("cpg_", "__")), (target, sym)


def test_dspic_hal_register_values_follow_the_datasheet(tmp_path):
    exe = tmp_path / "dspic_test"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{FIRMWARE / 'hal'}",
                    f"-I{FIRMWARE / 'core'}", str(FIRMWARE / "tests" / "dspic_hal_host_test.c"),
                    str(FIRMWARE / "hal" / "hal_dspic30f4011.c"), "-o", str(exe)], check=True)
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    regs: dict[str, list[int]] = {}
    for line in lines:
        for item in line.split():
            k, v = item.split("=")
            regs.setdefault(k, []).append(int(v))
    fcy = 7.3728e6 * 16 / 4  # XT crystal, PLL x16, FCY = FOSC / 4
    prescale = {0: 1, 1: 8, 2: 64, 3: 256}[(regs["T2CON"][0] >> 4) & 3]
    assert regs["T2CON"][0] & 0x8000  # TON
    assert (regs["PR2"][0] + 1) * prescale / fcy == pytest.approx(0.020, abs=1e-7)  # the 20 ms servo period
    assert all(v & 7 == 6 for k in ("OC1CON", "OC2CON", "OC3CON", "OC4CON") for v in regs[k])  # PWM mode
    for reg, pulse in zip(("OC1RS", "OC2RS", "OC3RS", "OC4RS"), (1000, 1250, 1500, 2000)):
        duty_s = regs[reg][-1] * prescale / fcy
        assert duty_s == pytest.approx(pulse * 1e-6, abs=0.5 * prescale / fcy)  # within half a timer count
    assert regs["OC1RS"][0] == round(1500e-6 * fcy / prescale)  # start-up: centred servos
    baud = fcy / (16 * (regs["U1BRG"][0] + 1))
    assert abs(baud / 115200 - 1) < 0.005 and regs["U1MODE"][0] & 0x8000 and regs["U1STA"][0] & 0x0400
    tad = ((regs["ADCON3"][0] & 0x3F) + 1) / 2 / fcy
    assert tad >= 154e-9  # the datasheet's minimum TAD for 10-bit conversions
    assert (regs["ADCON1"][0] >> 5) & 7 == 7 and regs["ADCON1"][0] & 0x8000  # auto-convert, ADON
    analog = [b for b in range(9) if not (regs["ADPCFG"][0] >> b) & 1]
    assert analog == [2, 3, 4, 5]  # table03: the angle sensors are AN2..AN5
    assert regs["ADCHS"] == [2, 3, 4, 5]
    assert [regs[f"adc{k}"][0] for k in range(4)] == [7, 107, 207, 307]  # 10-bit result, junk bits masked
    assert regs["tick_waits"] == [1] and regs["IFS0"] == [0]
    assert regs["mul_mismatches"] == [0]  # the XC16 multiply macro equals int64 arithmetic


def test_servo_channels_follow_table03(human, tmp_path):
    table = pd.read_csv(ROOT / "data" / "thesis" / "table03_dspic_pins.csv")
    pwm = table[table.function == "pwm"]
    channels = {row.signal: int(row.pin_name[2:]) - 1 for row in pwm.itertuples()}
    export(human, "fixed", tmp_path, range_duration_s=5.0, servo_channels=channels)
    text = (tmp_path / "generated" / "cpg_params.c").read_text()
    expected = ", ".join(f"{channels[j]}u" for j in human.joint_names)
    assert f"cpg_servo_channel[4] = {{{expected}}}" in text


def test_pulses_follow_the_calibration_and_playback_replays_the_table(exported, human, tmp_path):
    angles, _ = _host_run(exported["float64"], 50, tmp_path)
    manifest = json.loads((exported["float64"] / "manifest.json").read_text())
    assert manifest["format"] == "float64"
    for j in human.joints:
        # default calibration, the servos' nominal mapping (docs/protocol.md, "Angles"): 1500 us at the joint's
        # neutral angle (hips 0 deg, knees 135 deg), 10 us/deg
        neutral = 135.0 if j.name.endswith("knee") else 0.0
        expected = np.round(1500 + 10 * (angles[f"{j.name}_deg"] - neutral))
        assert np.abs(angles[f"{j.name}_pulse_us"] - expected).max() <= 1
    table = np.array([[100 * k - 2000, 5000 + 50 * k, -1500, 12000] for k in range(7)], dtype=np.int64)
    path = tmp_path / "table.csv"
    np.savetxt(path, table, fmt="%d", delimiter=",")
    out = tmp_path / "playback.csv"
    exe = exported["fixed"] / "build" / "host" / "cpg_host"
    subprocess.run([str(exe), "16", str(out), str(tmp_path / "s.csv"), "--playback", str(path)], check=True)
    played = pd.read_csv(out)[[f"{j}_deg" for j in human.joint_names]].to_numpy()
    rows = np.arange(16) % 7  # cyclic
    # the chip clamps table rows to the joints' limits as it does the network's commands: the left
    # knee's 50 .. 53 deg lie below its lower limit (60 deg)
    lo, hi = np.array([j.limits_deg for j in human.joints]).T
    assert (table[:, 1] / 100 < lo[1]).all()
    np.testing.assert_allclose(played, np.clip(table[rows] / 100, lo, hi), atol=1 / 65536)
    assert len(pd.read_csv(tmp_path / "s.csv")) == 0  # no network updates in playback


@pytest.mark.parametrize("order,integrator", [("jacobi", "split"), ("gauss-seidel", "joint")])
def test_update_orders_and_integrators_match_the_reference(order, integrator, tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path))
    ctl = load_controller(HALF_CENTRE)
    ctl = replace(ctl, network=replace(ctl.network, order=order, integrator=integrator))
    c = make_instance(ctl, backend="c").run(150)
    r = make_instance(ctl, backend="reference").run(150)
    np.testing.assert_array_equal(c.raster, r.raster)
    np.testing.assert_array_equal(c.commands_deg, r.commands_deg)
    np.testing.assert_array_equal(c.clamped, r.clamped)


def test_half_centre_fixed_point_with_adaptive_filter(tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path))
    ctl = load_controller(HALF_CENTRE)
    assert ctl.joints[0].filter.A > 0 and ctl.joints[0].filter.B > 0
    f = CInstance(ctl, "fixed").run(500)
    r = make_instance(ctl, backend="reference").run(500)
    assert r.clamped.any()  # the fixture's limits cut the swing: clamping is exercised
    np.testing.assert_array_equal(f.clamped, r.clamped)
    np.testing.assert_array_equal(f.raster, r.raster)
    assert np.abs(f.commands_deg - r.commands_deg).max() < 1e-3


def test_cli_export_writes_a_buildable_directory_and_manifest(tmp_path, capsys):
    out = tmp_path / "fw"
    assert main(["firmware", "export", str(HALF_CENTRE), "--number-format", "fixed", "--out", str(out),
                 "--range-run", "5", "--build", "host"]) == 0
    assert "fixed firmware" in capsys.readouterr().out
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["controller_sha256"] == hashlib.sha256(HALF_CENTRE.read_bytes()).hexdigest()
    assert manifest["format"] == "fixed" and manifest["range_run_s"] == 5.0
    assert len(manifest["scales"]["v_frac"]) == 2 and manifest["measured_ranges"]["steps"] == 2500
    assert (out / "build" / "host" / "cpg_host").exists()
    # a second make has nothing to redo: `make -q` exits 0 only then (tests/test_firmware_targets.py: and not after a change)
    subprocess.run(["make", "-q", "-C", str(out), "host"], check=True)


def test_a_controller_that_cannot_fit_is_refused_in_one_line(tmp_path, capsys):
    ctl = load_controller(HALF_CENTRE)
    net = ctl.network
    huge = replace(net, connections=tuple(replace(c, weight=-4e12) if c.source == "CPG1" else c
                                          for c in net.connections))
    path = tmp_path / "huge.yaml"
    save_controller(replace(ctl, network=huge), path)
    assert main(["firmware", "export", str(path), "--number-format", "fixed", "--out", str(tmp_path / "o"),
                 "--range-run", "2"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "CPG2" in err and "-4e+12" in err and "Traceback" not in err
    # the same controller still exports in float
    assert main(["firmware", "export", str(path), "--number-format", "float64", "--out", str(tmp_path / "f"),
                 "--range-run", "2"]) == 0


def test_joint_integrator_is_refused_in_fixed_point(tmp_path):
    ctl = load_controller(HALF_CENTRE)
    ctl = replace(ctl, network=replace(ctl.network, integrator="joint"))
    with pytest.raises(UserError, match="split integrator only"):
        export(ctl, "fixed", tmp_path, range_duration_s=1.0)


def test_a_machine_without_a_toolchain_reports_what_was_not_built(human, tmp_path, monkeypatch):
    import yaml

    from cpg.firmware import checks

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["firmware"]
    cfg = {**cfg, "range_run_s": 2.0, "pins": str(ROOT / cfg["pins"])}
    real = build.shutil.which
    monkeypatch.setattr(build.shutil, "which", lambda tool: None if tool == "avr-gcc" else real(tool))
    status = checks.export_and_build(human, "fixed", tmp_path / "fw", cfg, HUMAN)
    assert status["built"] == ["host", "cortex-m3"]
    assert status["not_built"] == {"avr": "missing avr-gcc"}
    assert json.loads((tmp_path / "fw" / "status.json").read_text()) == status
    with pytest.raises(build.ToolMissing, match="apt-get install -y gcc-avr"):
        build.make(tmp_path / "fw", "avr")


def test_host_program_output_compares_directly_with_cpg_angles(exported, human, tmp_path):
    """The float64 host program writes what `cpg angles` writes for the same controller and length."""
    angles, spikes = _host_run(exported["float64"], 100, tmp_path)
    assert main(["angles", str(HUMAN), "--duration", "2", "--out", str(tmp_path / "py"), "--no-record"]) == 0
    py_angles, py_spikes = pd.read_csv(tmp_path / "py" / "angles.csv"), pd.read_csv(tmp_path / "py" / "spikes.csv")
    cols = [f"{j}_deg" for j in human.joint_names]
    np.testing.assert_array_equal(angles[cols].to_numpy(), py_angles[cols].to_numpy())
    np.testing.assert_array_equal(angles.tick, py_angles.tick)
    pd.testing.assert_frame_equal(spikes, py_spikes[["step", "neuron"]])


def test_report_budget_verdict_reads_the_config_budget():
    """The firmware section's budget rows: worst tick against config firmware.budget (AVR: 50 % of 320,000)."""
    import yaml

    from cpg.firmware import checks

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["firmware"]
    limit = cfg["budget"]["avr_cycles"] * cfg["budget"]["avr_fraction"]

    def target(worst: float, unit: str) -> dict:
        return {"unit": unit, "mean_per_tick": worst, "max_per_tick": worst, "elf": {"flash": 1, "ram": 1},
                "tick_path": {"flash": 1, "ram": 1}, "float_symbols": []}

    status = {"refused": None, "not_built": {}, "built": ["host", "cortex-m3", "avr"]}
    checks_ = [{"controller": name, "soft_float_ops_per_tick": {"add": 1, "mul": 1, "div": 1, "cmp": 1},
                "formats": {"fixed": {"status": status, "targets": {
                    "cortex-m3": target(cfg["budget"]["cortex_m3_instructions"] + extra, "instructions"),
                    "avr": target(limit + extra, "cycles")}}}} for name, extra in (("at", 0), ("over", 1))]
    _, cost, _, _ = checks.report_rows(checks_, cfg)
    verdict = {(r["controller"], r["target"]): (r["within"], r["budget"]) for r in cost}
    assert verdict[("at", "avr")] == ("yes", limit) and verdict[("over", "avr")] == ("no", limit)
    assert verdict[("at", "cortex-m3")][0] == "yes" and verdict[("over", "cortex-m3")][0] == "no"
