"""Sensor inputs in the generated C (backend "c"): the same input term as the Python backends.

The C core runs its own copy of the input term (cpg_inputs in firmware/core/cpg_core.c), so these
compare it with `cpg.model.inputs.input_currents` as the reference and numba backends run it:
float64 bit for bit, float32 bit for bit against numba's float32, fixed point within 1 deg of
float64 over 60 s of one sensor trace.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

import cpg.firmware  # noqa: F401  (registers the "c" backend)
from cpg.errors import UserError
from cpg.firmware import build, export
from cpg.firmware.ctypes_backend import CInstance
from cpg.model.controller import controller_from_dict, load_controller
from cpg.sim.backends import make_instance
from test_controller import hco_controller
from test_controller_inputs import RESET_PULSE, ZERO_GAINS, first_spike_after, sensor_trace, ticked, with_inputs

ROOT = Path(__file__).resolve().parents[1]
HUMAN = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
MINUTE_TICKS = 3000  # 60 s of 20 ms ticks


@pytest.fixture(autouse=True)
def firmware_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path_factory.getbasetemp() / "fw-cache"))


@pytest.fixture(scope="module")
def human():
    return load_controller(HUMAN)


def human_with_inputs(human, pulse=2000.0, angle_gain=5.0, drive_gain=20.0, delay_ticks=1):
    """Foot contact resets each side's half-centre neuron; the hips' measured angles and a tonic drive
    feed them continuously (magnitudes of the network's own currents: a = 150, weights ~1e5)."""
    data = copy.deepcopy(human.to_dict())
    data["format_version"] = 2
    data["inputs"] = {"delay_ticks": delay_ticks, "sensors": [
        {"name": "left_foot", "pulse": {"edge": "rising", "ticks": 2, "amplitude": {"CPG1": pulse}}},
        {"name": "right_foot", "pulse": {"edge": "rising", "seconds": 0.04, "amplitude": {"CPG2": pulse}}},
        {"name": "left_shin", "pulse": {"edge": "falling", "ticks": 1, "amplitude": {"CPG2": -pulse}}},
        {"name": "left_hip_angle", "gain": {"CPG1": angle_gain}},
        {"name": "right_hip_angle", "gain": {"CPG2": angle_gain}},
        {"name": "drive", "gain": {"CPG1": drive_gain, "CPG2": drive_gain}}]}
    return controller_from_dict(data, "human_closed_loop.yaml")


@pytest.fixture(scope="module")
def recorded_trace(human):
    """A sensor trace as a run records it: the open-loop controller's own joint commands as the
    measured angles, a foot switch closed while its hip is ahead of the other, a drive of 1."""
    commands = make_instance(human, "numba").run(MINUTE_TICKS).commands_deg
    names = human.joint_names
    lh, rh = commands[:, names.index("left_hip")], commands[:, names.index("right_hip")]
    return [{**{f"{j}_angle": float(commands[k, c]) for c, j in enumerate(names)},
             "left_foot": float(lh[k] > rh[k]), "right_foot": float(rh[k] >= lh[k]),
             "left_shin": float((k // 37) % 2), "right_shin": None, "drive": 1.0} for k in range(MINUTE_TICKS)]


def commands_and_spikes(inst, trace):
    outs = [inst.tick(s) for s in trace]
    return np.array([o.commands_deg for o in outs]), np.concatenate([o.spikes for o in outs])


def test_zero_gains_leave_the_c_backends_spikes_those_of_the_open_loop(human):
    ol = hco_controller(50)
    trace = sensor_trace(200)
    open_loop = make_instance(ol, "numba").run(200).raster
    assert np.array_equal(ticked(make_instance(with_inputs(ol, ZERO_GAINS), "c"), trace), open_loop)
    zero = human_with_inputs(human, 0.0, 0.0, 0.0)
    trace = [{"left_foot": float((k // 20) % 2), "left_hip_angle": -12.5, "drive": 3.0} for k in range(100)]
    for fmt in ("float64", "fixed"):
        closed = ticked(CInstance(zero, fmt), trace)
        assert np.array_equal(closed, CInstance(human, fmt).run(100).raster), fmt


def test_a_phase_reset_pulse_shifts_the_oscillator_by_the_same_amount_in_reference_numba_and_c():
    ol = hco_controller(50)
    ctl = with_inputs(ol, RESET_PULSE)
    S = ctl.steps_per_tick
    free = make_instance(ol, "numba").run(150).raster
    trace = [{"left_foot": 1.0 if 40 <= k < 60 else 0.0} for k in range(150)]
    shifts = {}
    for backend in ("reference", "numba", "c"):
        raster = ticked(make_instance(ctl, backend), trace)
        assert np.array_equal(raster[:41 * S], free[:41 * S]), backend  # heard at tick 41: nothing before
        shifts[backend] = first_spike_after(free, 0, 41 * S) - first_spike_after(raster, 0, 41 * S)
        if backend == "reference":
            expected = raster
        assert np.array_equal(raster, expected), backend
    assert shifts["reference"] == shifts["numba"] == shifts["c"] > 0


def test_float64_c_equals_numba_with_every_input_kind(human, recorded_trace):
    ctl = human_with_inputs(human)
    trace = recorded_trace[:400]
    c_cmd, c_spk = commands_and_spikes(make_instance(ctl, "c"), trace)
    n_cmd, n_spk = commands_and_spikes(make_instance(ctl, "numba"), trace)
    np.testing.assert_array_equal(c_spk, n_spk)
    np.testing.assert_array_equal(c_cmd, n_cmd)
    open_loop = make_instance(human, "numba").run(400).raster
    assert not np.array_equal(n_spk, open_loop)  # the inputs act


def test_float32_c_equals_numba_float32_with_inputs(human, recorded_trace):
    ctl = human_with_inputs(human)
    trace = recorded_trace[:200]
    c_cmd, c_spk = commands_and_spikes(make_instance(ctl, "c", "float32"), trace)
    n_cmd, n_spk = commands_and_spikes(make_instance(ctl, "numba", "float32"), trace)
    np.testing.assert_array_equal(c_spk, n_spk)
    np.testing.assert_array_equal(c_cmd, n_cmd)


def test_fixed_point_with_a_recorded_sensor_trace_stays_within_1_deg_over_60_s(human, recorded_trace):
    ctl = human_with_inputs(human)
    exact, _ = commands_and_spikes(make_instance(ctl, "numba"), recorded_trace)
    free = make_instance(human, "numba").run(MINUTE_TICKS).commands_deg
    assert np.abs(exact - free).max() > 10.0  # the closed loop walks differently from the open loop
    inst = CInstance(ctl, "fixed")
    fixed, _ = commands_and_spikes(inst, recorded_trace)
    assert np.abs(fixed - exact).max() <= 1.0
    assert inst.saturations() == 0


def test_fixed_point_refuses_a_level_beyond_q16(human):
    inst = CInstance(human_with_inputs(human), "fixed")
    with pytest.raises(UserError, match="within \\+-32767"):
        inst.tick({"drive": 1e6})


BENCH_TICKS = 25


@pytest.mark.parametrize("target", ["cortex-m3", "avr"])
def test_every_target_computes_the_hosts_commands_with_inputs(human, target, tmp_path):
    """The bench firmware feeds every input a 0/1 square wave (5 ticks each) right before each tick
    (firmware/targets/bench_main.c): the host library with no sensor delay, fed the same, must give
    the same Q16 commands (integer-exact fixed point)."""
    if build.missing_tools(target):
        pytest.skip(f"no {target} toolchain: {build.missing_tools(target)}")
    ctl = human_with_inputs(human, delay_ticks=0)
    names = [s.name for s in ctl.inputs.sensors]
    inst = CInstance(ctl, "fixed")
    cmd = np.array([inst.tick({n: float((k // 5) % 2) for n in names}).commands_deg for k in range(BENCH_TICKS)])
    open_loop = CInstance(human, "fixed").run(BENCH_TICKS).commands_deg
    assert not np.array_equal(cmd, open_loop)  # the inputs act within the bench's ticks
    export(ctl, "fixed", tmp_path, range_duration_s=20.0, tolerance_deg=None, measure=False)
    build.make(tmp_path, target, BENCH_TICKS=BENCH_TICKS)
    result = (build.run_cortex_m3 if target == "cortex-m3" else build.run_avr)(tmp_path)
    assert result.ticks == BENCH_TICKS
    assert result.checksum == build.host_checksum(np.round(cmd * 65536).astype(np.int64))
    assert result.saturations == 0


def test_the_benchmarks_closed_loop_fixture_is_the_controller_tested_here(human):
    """benchmarks/bench_firmware.py times tests/data/firmware/human_closed_loop_controller.yaml."""
    fixture = load_controller(HUMAN.with_name("human_closed_loop_controller.yaml"))
    built = human_with_inputs(human)
    assert fixture.inputs == built.inputs and fixture.network.to_dict() | {"name": None} == built.network.to_dict() | {"name": None}
    assert [j.to_dict() for j in fixture.joints] == [j.to_dict() for j in built.joints]


def test_an_input_current_beyond_the_v_format_saturates_and_is_counted(human):
    """A drive far beyond anything the range run saw (h I of 6e6 against v formats of Q12 and more):
    the fixed build saturates (the input term's product and sums use the core's saturating
    operations) and counts it, as it does for v, G and the filter."""
    inst = CInstance(human_with_inputs(human, drive_gain=1e5), "fixed")
    inst.tick({"drive": 30000.0})
    assert inst.saturations() == 0  # heard one tick late
    inst.tick({"drive": 30000.0})
    assert inst.saturations() > 0


# --- the range run fed a sensor trace (issue 22 item 1, issue 23 item 2) ---------------------------------------------

REFLEX = HUMAN.with_name("human_closed_loop_controller.yaml")


@pytest.fixture(scope="module")
def physics_trace():
    """60 s of the reflex controller walking in the contact model (pitch locked, no sensor noise):
    the samples its network was given, as `inst.tick` takes them."""
    from cpg.physics import Simulator
    from cpg.physics.closed_loop import run_closed_loop
    from cpg.robot import load_geometry, load_servos

    sim = Simulator(load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv"),
                    load_servos(ROOT / "data" / "thesis" / "table01_servos.csv"))
    run = run_closed_loop(sim, load_controller(REFLEX), duration_s=MINUTE_TICKS * 0.02)
    assert run.ticks == MINUTE_TICKS and run.trajectory.fell_at_s is None
    return [{n: float(v) for n, v in zip(run.input_names, row) if np.isfinite(v)} or None for row in run.sensor_levels]


def fixed_build(ctl, out, **kw):
    e = export(ctl, "fixed", out, tolerance_deg=None, measure=False, **kw)
    build.make(out, "host-lib")
    return e, CInstance(ctl, "fixed", library=Path(out) / "build" / "host" / "libcpg.so")


def test_fixed_point_sized_on_a_physics_trace_stays_within_1_deg_of_float64_over_60_s(physics_trace, tmp_path):
    ctl = load_controller(REFLEX)
    exact, _ = commands_and_spikes(make_instance(ctl, "numba"), physics_trace)
    e, inst = fixed_build(ctl, tmp_path / "trace", sensor_trace=physics_trace)
    fixed, _ = commands_and_spikes(inst, physics_trace)
    assert np.abs(fixed - exact).max() <= 1.0
    assert inst.saturations() == 0
    rec = e.manifest["range_inputs"]
    assert rec["trace_ticks"] == MINUTE_TICKS and "sensor trace" in rec["method"]
    # sized on the open-loop range run alone (as before), the same trace saturates the same formats' core
    e0, open_sized = fixed_build(ctl, tmp_path / "open")
    commands_and_spikes(open_sized, physics_trace)
    assert open_sized.saturations() > 0
    assert e0.manifest["range_inputs"]["method"].startswith("open-loop range run only")
    wide, narrow = np.array(e.manifest["scales"]["v_frac"]), np.array(e0.manifest["scales"]["v_frac"])
    assert (wide <= narrow).all() and (wide < narrow).any()  # the trace's v reaches further: coarser formats
    # a foot pulse bursts CPG2, whose weight of -2.3e7 drives left_hip_CPG8's v to about -3e5: the 12 fraction bits
    # of v's resolution (1e-3 of vthresh - c = 0.4) leave it less than the headroom of 4 (docs/firmware.md)
    squeezed = {b["neuron"]: b["v_headroom"] for b in e.manifest["scales"]["neurons"] if "v_headroom" in b}
    assert set(squeezed) >= {"left_hip_CPG8", "right_hip_CPG8"} and all(1.0 <= h < 4.0 for h in squeezed.values())
    assert not any("v_headroom" in b for b in e0.manifest["scales"]["neurons"])


def test_an_open_loop_export_ignores_a_sensor_trace(human, physics_trace, tmp_path):
    """No inputs: nothing to feed, so the export (manifest and C files) is the one without a trace."""
    a = export(human, "fixed", tmp_path / "a", range_duration_s=10.0, measure=False)
    export(human, "fixed", tmp_path / "b", range_duration_s=10.0, measure=False, sensor_trace=physics_trace)
    assert "range_inputs" not in a.manifest
    for name in ("manifest.json", "generated/cpg_params.h", "generated/cpg_params.c"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_the_v_headroom_gives_way_to_resolution_only_down_to_min_headroom(physics_trace, tmp_path):
    from cpg.firmware.fixed import FixedSettings

    with pytest.raises(UserError, match="cannot hold neuron left_hip_CPG8.*least headroom 4"):
        export(load_controller(REFLEX), "fixed", tmp_path, measure=False, sensor_trace=physics_trace,
               fixed_settings=FixedSettings(min_headroom=4.0))
    assert not (tmp_path / "manifest.json").exists()
    for bad in ({"min_headroom": 0.5}, {"headroom": 2.0, "min_headroom": 3.0}, {"min_headroom": math.nan}):
        with pytest.raises(UserError, match="min_headroom"):
            FixedSettings(**bad)
