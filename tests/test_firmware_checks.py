"""What the firmware export refuses, and why what it accepts is right (issue 27).

Each refusal is one line naming the key, option or quantity and its value, before any output
file; each acceptance that used to be wrong (a tiny scale divisor, a +-1e5 deg range: the
fixed-point angle used to wrap int32 and flip the hip between its limits) is run against
float64 and must equal it clamped. The chip's own clamps (table playback in the core, the
link's mechanical stops) are tested on the firmware.
"""

from __future__ import annotations

import importlib
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from cpg.cli import main
from cpg.errors import UserError
from cpg.firmware.ctypes_backend import CInstance
from cpg.firmware.export import export
from cpg.firmware.fixed import FixedSettings
from cpg.model.controller import controller_from_dict, load_controller
from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "firmware"
HUMAN = DATA / "human_combined_controller.yaml"
HALF_CENTRE = DATA / "half_centre_controller.yaml"
INT32_MAX = 2**31 - 1
fw_export = importlib.import_module("cpg.firmware.export")  # the module (the package exports the function)


def _human_with(tmp_path: Path, name: str, change) -> Path:
    data = yaml.safe_load(HUMAN.read_text())
    change(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _cli_error(args: list[str], capsys) -> tuple[int, str]:
    code = main(args)
    err = capsys.readouterr().err.strip()
    return code, err


def _one_line(err: str) -> None:
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err


def _hip(data):
    return data["readout"]["joints"][0]


@pytest.mark.parametrize("name,change,expect", [
    ("fc1_300", lambda d: _hip(d)["filter"].update(fc1=300.0), "fc1 = 300.0 Hz is not below the Nyquist frequency 250"),
    ("fc2_250", lambda d: _hip(d)["filter"].update(fc2=250.0), "fc2 = 250.0 Hz is not below the Nyquist"),
    ("limits_disjoint", lambda d: _hip(d).update(limits_deg=[100.0, 120.0]), "limits_deg [100, 120] do not overlap"),
    ("tick_1e6", lambda d: d.update(servo_tick_s=1e6), "servo_tick_s = 1000000.0 s is outside (0, 1]"),
    ("b_negative", lambda d: _hip(d)["filter"].update(B=-1.0), "filter B must be >= 0"),
])
def test_controller_file_checks_refuse_before_any_output(name, change, expect, tmp_path, capsys):
    path = _human_with(tmp_path, name, change)
    out = tmp_path / "out"
    code, err = _cli_error(["firmware", "export", str(path), "--number-format", "fixed", "--out", str(out)], capsys)
    assert code == 1 and expect in err and str(path) in err, err
    assert name == "tick_1e6" or "'left_hip'" in err, err
    _one_line(err)
    assert not out.exists()


def test_partly_overlapping_limits_are_accepted():
    """The half-centre fixture's limits cut its swing (they overlap range_deg): a valid controller."""
    data = yaml.safe_load(HALF_CENTRE.read_text())
    j = data["readout"]["joints"][0]
    lo, hi = j["range_deg"]
    assert j["limits_deg"][0] > lo and j["limits_deg"][1] < hi
    controller_from_dict(data, "half_centre")


@pytest.mark.parametrize("option,value", [("--headroom", "inf"), ("--headroom", "nan"), ("--headroom", "0.5"),
                                          ("--tolerance", "nan"), ("--tolerance", "-1"), ("--range-run", "inf")])
def test_bad_numbers_on_the_command_line_are_usage_errors(option, value, tmp_path, capsys):
    code = main(["firmware", "export", str(HALF_CENTRE), "--number-format", "fixed", "--out", str(tmp_path / "o"), option, value])
    assert code == 2
    err = capsys.readouterr().err
    assert option in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_what_the_core_cannot_count_is_refused_before_the_range_run(monkeypatch):
    ctl = load_controller(HALF_CENTRE)
    net = ctl.network

    def no_range_run(*args, **kwargs):
        raise AssertionError("the range run started")

    monkeypatch.setattr(fw_export, "measure_ranges", no_range_run)
    neurons = tuple(replace(net.neurons[0], name=f"N{i}") for i in range(256))
    big = replace(ctl, network=replace(net, neurons=net.neurons + neurons))
    with pytest.raises(UserError, match="at most 255 neurons, got 258"):
        export(big, "fixed", "/nonexistent/never-written")
    slow = replace(ctl, network=replace(net, h=1e-4), servo_tick_s=0.03)  # 300 updates per tick
    with pytest.raises(UserError, match="300 network updates .* at most 255 per tick"):
        export(slow, "fixed", "/nonexistent/never-written")
    wide = replace(ctl, joints=(replace(ctl.joints[0], limits_deg=(-1e5, 1e5)),))
    with pytest.raises(UserError, match=r"limits_deg \[-100000, 100000\] reach beyond \+-32767 deg"):
        export(wide, "float64", "/nonexistent/never-written")
    with pytest.raises(UserError, match=r"range run .* of 1e\+09 s: .* neuron updates"):
        export(ctl, "fixed", "/nonexistent/never-written", range_duration_s=1e9)


def test_a_range_run_shorter_than_a_period_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    code, err = _cli_error(["firmware", "export", str(HUMAN), "--number-format", "fixed", "--out", str(out),
                            "--range-run", "0.02"], capsys)
    assert code == 1 and "--range-run" in err and "0.02 s" in err and "no full period" in err
    _one_line(err)
    assert not out.exists()
    # one 1.5 Hz period (0.67 s) is not yet two upward crossings from a warm start at an arbitrary phase;
    # 2 s is
    export(load_controller(HUMAN), "fixed", tmp_path / "ok", range_duration_s=2.0, measure=False)


def test_a_format_beyond_the_tolerance_is_refused_unless_accepted(tmp_path, capsys):
    """float32 of the human controller: its inhibited neurons reach |v| ~ 1e5, where single precision
    resolves 0.008, spikes drift, and the commands end up ~3 deg off float64 (docs/firmware.md)."""
    out = tmp_path / "f32"
    code, err = _cli_error(["firmware", "export", str(HUMAN), "--number-format", "float32", "--out", str(out),
                            "--range-run", "20"], capsys)
    assert code == 1 and "deg off float64" in err and "tolerance of 1 deg" in err and "--accept-error" in err
    _one_line(err)
    assert not out.exists()
    assert main(["firmware", "export", str(HUMAN), "--number-format", "float32", "--out", str(out), "--range-run", "20",
                 "--accept-error"]) == 0
    printed = capsys.readouterr().out
    assert "worst angle error of float32 against float64" in printed and "--accept-error" in printed
    worst = float(printed.split("ticks: ")[1].split(" deg")[0])
    assert 1.0 < worst < 10.0
    assert main(["firmware", "export", str(HUMAN), "--number-format", "float32", "--out", str(tmp_path / "f32b"),
                 "--range-run", "20", "--tolerance", "10"]) == 0


def _wraps_in_int32(run) -> bool:
    """True when some pre-limit float64 angle does not fit int32 in Q16.16 (the old core wrapped there)."""
    return bool((np.abs(run.angles_deg) * 65536 > INT32_MAX).any())


@pytest.mark.parametrize("name,change", [
    ("divisor_1e-3", lambda d: _hip(d)["scale"].update(positive=1e-3, negative=1e-3)),
    ("range_1e5", lambda d: _hip(d).update(range_deg=[-1e5, 1e5])),
])
def test_a_readout_beyond_int32_saturates_and_equals_float64_clamped(name, change, tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    ctl = load_controller(_human_with(tmp_path, name, change))
    ref = make_instance(ctl, backend="reference").run(1500)  # 30 s, 45 periods
    assert _wraps_in_int32(ref)  # the case the int32 readout got wrong
    assert ref.clamped[:, 0].mean() > 0.5  # the hip is pinned at its limits most of the time
    fixed = CInstance(ctl, "fixed").run(1500)
    np.testing.assert_array_equal(fixed.raster, ref.raster)
    np.testing.assert_array_equal(fixed.clamped, ref.clamped)
    assert np.abs(fixed.commands_deg - ref.commands_deg).max() < 0.01


def test_a_scale_too_small_for_any_format_is_refused_by_name(tmp_path, capsys):
    path = _human_with(tmp_path, "tiny", lambda d: _hip(d)["scale"].update(positive=1e-12))
    code, err = _cli_error(["firmware", "export", str(path), "--number-format", "fixed", "--out", str(tmp_path / "o")], capsys)
    assert code == 1 and "left_hip's scale positive = 1e-12" in err
    _one_line(err)
    assert not (tmp_path / "o").exists()
    # `cpg angles --number-format fixed` runs the same export: the same line, no OverflowError
    code, err = _cli_error(["angles", str(path), "--duration", "1", "--out", str(tmp_path / "a"), "--backend", "c",
                            "--number-format", "fixed", "--no-record"], capsys)
    assert code == 1 and "scale positive = 1e-12" in err
    _one_line(err)


def test_filter_gain_is_bounded_for_every_spike_interval_the_core_counts(tmp_path):
    """gain1 = alpha1 (1 + B h n) in Q24 (< 128) for n up to the uint16 counter's 65535: with A = 0
    it grows with n, K B h n / (1 + K) ~ 8.6 B at fc1 = 5 Hz; B = 100 needs 860."""
    ctl = load_controller(HALF_CENTRE)
    j = ctl.joints[0]
    k1 = 2 * math.pi * 5.0 * ctl.network.h
    assert k1 * (1 + 100 * ctl.network.h * 65535) / (1 + k1) > 128
    steep = replace(ctl, joints=(replace(j, filter=replace(j.filter, fc1=5.0, A=0.0, B=100.0)),))
    with pytest.raises(UserError, match="filter gain alpha1 .* reaches"):
        export(steep, "fixed", tmp_path / "o", range_duration_s=5.0, measure=False)
    fine = replace(ctl, joints=(replace(j, filter=replace(j.filter, fc1=5.0, A=0.0, B=10.0)),))
    export(fine, "fixed", tmp_path / "o", range_duration_s=5.0, measure=False)


def test_fixed_settings_refuse_inf_and_nan():
    for bad in ({"headroom": math.inf}, {"headroom": math.nan}, {"min_v_resolution": 0.0}, {"min_filter_bits": 40}):
        with pytest.raises(UserError):
            FixedSettings(**bad)


# -- edges: refused, or fixed within 1 deg of float64 over 60 s -------------------------------------

def _edge(ctl, kind: str, value: float):
    net = ctl.network
    j = ctl.joints[0]
    if kind == "divisor":
        return replace(ctl, joints=(replace(j, positive=value, negative=value),))
    if kind == "range":
        return replace(ctl, joints=(replace(j, range_deg=(-value, value), limits_deg=(-min(value, 90), min(value, 90))),))
    if kind == "weight":
        return replace(ctl, network=replace(net, connections=tuple(replace(c, weight=value) for c in net.connections)))
    if kind == "gain":
        return replace(ctl, joints=(replace(j, terms=tuple((n, value * g) for n, g in j.terms)),))
    raise ValueError(kind)


EDGES = [("divisor", 1e-9), ("divisor", 1e-4), ("divisor", 1e4), ("range", 1e-3), ("range", 3e4),
         ("weight", -1e-3), ("weight", -1e6), ("weight", -4e12), ("gain", 1e-6), ("gain", 1e6)]


@pytest.mark.parametrize("kind,value", EDGES)
def test_edge_controllers_are_refused_or_within_one_degree(kind, value, tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    ctl = _edge(load_controller(HALF_CENTRE), kind, value)
    try:
        ref = make_instance(ctl, backend="reference").run(3000)
    except UserError:
        return  # the float64 reference itself refuses (diverged): nothing to export
    try:
        export(ctl, "fixed", tmp_path / "fw")  # measured against float64, tolerance 1 deg
    except UserError as exc:
        assert len(str(exc).splitlines()) == 1
        return
    fixed = CInstance(ctl, "fixed").run(3000)  # an independent build and run
    assert np.abs(fixed.commands_deg - ref.commands_deg).max() <= 1.0


# -- the chip's clamps: the link's mechanical stops ---------------------------------------------------

def test_the_link_clamps_table_rows_to_the_mechanical_stops(tmp_path):
    """A table the host should have refused (hip 200 deg, knee 0 deg) sent frame by frame: the robot
    firmware commands the stops (hips +-90, knees 60 .. 180 deg), never the rows."""
    from cpg.hardware import protocol as p
    from cpg.hardware.link import Link, open_port
    from cpg.hardware.virtual import VirtualRobot

    rows = [[20000, 0, -20000, 19000], [4500, 12000, -4500, 6000]]
    with VirtualRobot("host") as robot, Link(open_port(robot.port)) as link:
        link.handshake()
        link.command(p.TABLE_BEGIN, p.table_begin_body(len(rows)))
        link.command(p.TABLE_CHUNK, p.table_chunk_body(0, rows))
        link.command(p.STREAM, p.stream_body(True, 1))
        link.command(p.START, p.start_body(p.MODE_TABLE))
        seen: dict[int, tuple[int, ...]] = {}
        deadline = time.monotonic() + 10.0
        while len(seen) < 2 and time.monotonic() < deadline:
            for _, s in link.drain_samples():
                if s.state == p.STATE_TABLE:
                    seen[s.run_tick % 2] = (tuple(s.command_cdeg), tuple(s.pulse_us))
            time.sleep(0.02)
        link.command(p.STOP)
    assert seen[0][0] == (9000, 6000, -9000, 18000)
    assert seen[1][0] == (4500, 12000, -4500, 6000)  # inside the stops: unchanged
    lo = p.PULSE_CENTRE_US + (np.array([-90, 60, -90, 60]) - np.array(p.NEUTRAL_DEG)) * p.PULSE_US_PER_DEG
    hi = p.PULSE_CENTRE_US + (np.array([90, 180, 90, 180]) - np.array(p.NEUTRAL_DEG)) * p.PULSE_US_PER_DEG
    pulses = np.array(seen[0][1])
    assert np.all(pulses >= np.minimum(lo, hi) - 1) and np.all(pulses <= np.maximum(lo, hi) + 1)


def test_the_link_stops_in_the_protocol_header_are_the_thesis_stops():
    text = (ROOT / "firmware" / "link" / "protocol.h").read_text()
    lo = text.split("#define LINK_MECH_MIN_CDEG")[1].split("\n")[0]
    hi = text.split("#define LINK_MECH_MAX_CDEG")[1].split("\n")[0]
    assert yaml.safe_load(lo.replace("{", "[").replace("}", "]")) == [-9000, 6000, -9000, 6000]
    assert yaml.safe_load(hi.replace("{", "[").replace("}", "]")) == [9000, 18000, 9000, 18000]


def test_angles_dtype_fixed_runs_the_c_build_without_naming_the_backend(tmp_path, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    common = ["angles", str(HUMAN), "--duration", "2", "--no-record"]
    assert main(common + ["--number-format", "fixed", "--out", str(tmp_path / "a")]) == 0  # was: numba has no dtype fixed
    assert main(common + ["--backend", "c", "--number-format", "fixed", "--out", str(tmp_path / "b")]) == 0
    assert main(common + ["--out", str(tmp_path / "f64")]) == 0
    a, b = ((tmp_path / d / "angles.csv").read_text() for d in ("a", "b"))
    assert a == b
    import pandas as pd

    fixed, ref = (pd.read_csv(tmp_path / d / "angles.csv") for d in ("a", "f64"))
    cols = [c for c in ref.columns if c.endswith("_deg")]
    assert 0 < np.abs(fixed[cols].to_numpy() - ref[cols].to_numpy()).max() < 1e-3  # fixed point, not float64


def test_pipeline_run_lengths_beyond_the_work_limit_fail_the_job_in_one_line(tmp_path):
    """`firmware.range_run_s: 1e12` used to be reported as every format "refused" (or run for days),
    `firmware.equivalence_s: 1e9` to allocate a 1e12-update raster; both now stop the job at once."""
    from cpg.firmware.checks import check_controller, export_and_build

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["firmware"]
    cfg["pins"] = str(ROOT / cfg["pins"])
    ctl = load_controller(HALF_CENTRE)
    with pytest.raises(UserError, match=r"firmware.range_run_s\) of 1e\+12 s"):
        export_and_build(ctl, "fixed", tmp_path / "x", {**cfg, "range_run_s": 1e12}, HALF_CENTRE)
    assert not (tmp_path / "x").exists()
    with pytest.raises(UserError, match=r"firmware.equivalence_s = 1000000000.0 s"):
        check_controller(ctl, {}, {**cfg, "equivalence_s": 1e9})


def test_the_saturating_readout_gives_the_same_commands_on_every_target(tmp_path):
    """The 64-bit readout on the Cortex-M3 (QEMU) and the AVR (simavr, avr-gcc's 64-bit helpers) equals
    the host's, over ticks whose float64 pre-limit angle is beyond int32 in Q16 (a 1e-3 divisor)."""
    from cpg.firmware import build

    ticks = 40
    ctl = load_controller(_human_with(tmp_path, "divisor", lambda d: _hip(d)["scale"].update(positive=1e-3,
                                                                                           negative=1e-3)))
    ref = make_instance(ctl, backend="reference").run(ticks)
    assert _wraps_in_int32(ref) and {-45.0, 45.0} <= set(ref.commands_deg[:, 0])  # both limits, both signs of y
    d = tmp_path / "fw"
    export(ctl, "fixed", d, range_duration_s=20.0)
    for target in ("host", "cortex-m3", "avr"):
        build.make(d, target, BENCH_TICKS=ticks)
    build.run_host(d, ticks, tmp_path / "angles.csv", tmp_path / "spikes.csv")
    import pandas as pd

    angles = pd.read_csv(tmp_path / "angles.csv")
    cmd = angles[[f"{j}_deg" for j in ctl.joint_names]].to_numpy()
    assert np.abs(cmd - ref.commands_deg).max() < 0.01
    expected = build.host_checksum(np.round(cmd * 65536).astype(np.int64))
    for result in (build.run_cortex_m3(d), build.run_avr(d)):
        assert result.ticks == ticks and result.checksum == expected, result.target


def test_float32_refuses_constants_it_cannot_hold(tmp_path):
    """A divisor below float32's smallest normal becomes 0 (y / 0: inf, or nan at y = 0) and a range of
    +-1e39 deg an inf half-width: refused by name; float64 takes both."""
    ctl = load_controller(HALF_CENTRE)
    j = ctl.joints[0]
    for joint, expect in ((replace(j, positive=1e-46), "scale positive = 1e-46 is below float32's smallest"),
                          (replace(j, range_deg=(-1e39, 1e39)), r"range_deg \[-1e\+39, 1e\+39\] is beyond float32"),
                          (replace(j, terms=tuple((n, 1e39) for n, _ in j.terms)), r"float32 cannot hold cpg_term_gain")):
        c = replace(ctl, joints=(joint,))
        with pytest.raises(UserError, match=expect):
            export(c, "float32", tmp_path / "f32", range_duration_s=5.0, measure=False)
        assert not (tmp_path / "f32").exists()
        export(c, "float64", tmp_path / "f64", range_duration_s=5.0, measure=False)
