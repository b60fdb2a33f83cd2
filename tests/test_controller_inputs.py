"""Sensor inputs (controller format version 2): the input term, tick(sensors), every Python backend."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from cpg.errors import UserError
from cpg.model.controller import controller_from_dict, load_controller, save_controller
from cpg.model.inputs import InputState, input_currents, input_plan, inputs_from_dict
from cpg.sim.backends import make_instance
from test_controller import hco_controller

PY_BACKENDS = ("reference", "numba")


@pytest.fixture(scope="module")
def open_loop():
    return hco_controller(50)


def with_inputs(ctl, sensors, delay_ticks=None):
    data = copy.deepcopy(ctl.to_dict())
    data["format_version"] = 2
    data["inputs"] = {"sensors": sensors, **({} if delay_ticks is None else {"delay_ticks": delay_ticks})}
    return controller_from_dict(data, "test.yaml")


def sensor_trace(n_ticks, seed=0):
    """Switches that close and open, an angle that moves, a drive: a plausible recorded sample."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_ticks)
    foot = ((t // 25) % 2).astype(float)
    return [{"left_foot": foot[k], "right_foot": 1.0 - foot[k], "left_shin": float(rng.random() < 0.1),
             "left_hip_angle": float(20 * np.sin(k / 8.0)), "drive": 1.0} for k in range(n_ticks)]


def ticked(inst, trace):
    return np.concatenate([inst.tick(s).spikes for s in trace])


ZERO_GAINS = [{"name": "left_foot", "gain": {"CPG1": 0.0, "CPG2": 0.0},
               "pulse": {"edge": "rising", "ticks": 4, "amplitude": {"CPG1": 0.0}}},
              {"name": "left_hip_angle", "gain": {"CPG2": 0.0}},
              {"name": "drive", "gain": {"CPG1": 0.0}}]
RESET_PULSE = [{"name": "left_foot", "pulse": {"edge": "rising", "ticks": 3, "amplitude": {"CPG1": 20.0}}}]


def test_the_input_term_adds_gains_then_running_pulses():
    """A constructed case with the currents known by hand, edges and a pulse's length included."""
    inputs = inputs_from_dict({"delay_ticks": 0, "sensors": [
        {"name": "left_foot", "gain": {"B": 2.0}, "pulse": {"edge": "rising", "ticks": 2, "amplitude": {"A": 10.0}}},
        {"name": "left_knee_angle", "gain": {"A": -0.5, "B": 1.0}},
        {"name": "right_shin", "pulse": {"edge": "falling", "threshold": 0.5, "seconds": 0.02, "amplitude": {"B": -3.0}}},
    ]}, "t", ["A", "B"], ["left_knee"], 0.02)
    plan = input_plan(inputs, ["A", "B"])
    state = InputState.start(plan)
    nan = np.nan
    expected = [  # (left_foot, left_knee_angle, right_shin) -> (i_A, i_B)
        ((0.0, 4.0, 1.0), (-2.0, 4.0)),     # first sample: no edge yet
        ((1.0, 4.0, 1.0), (8.0, 6.0)),      # rising edge: the pulse starts on this tick
        ((1.0, nan, 0.0), (10.0, -1.0)),    # its second tick; knee absent; shin falls: -3 for one tick
        ((1.0, 2.0, 0.0), (-1.0, 4.0)),     # the foot pulse is over
        ((nan, nan, nan), (0.0, 0.0)),      # nothing heard: open loop
        ((0.0, 0.0, 1.0), (0.0, 0.0)),
        ((1.0, 0.0, 1.0), (10.0, 2.0)),     # a new edge after a low sample restarts the pulse
    ]
    for levels, want in expected:
        i_ext, state = input_currents(plan, np.array(levels), state)
        assert i_ext.tolist() == list(want), (levels, i_ext)


@pytest.mark.parametrize("backend", PY_BACKENDS)
def test_zero_gains_leave_the_spikes_of_the_open_loop_controller(open_loop, backend):
    ctl = with_inputs(open_loop, ZERO_GAINS)
    trace = sensor_trace(200)
    assert np.array_equal(ticked(make_instance(ctl, backend), trace), make_instance(open_loop, backend).run(200).raster)


@pytest.mark.parametrize("backend", PY_BACKENDS)
def test_no_sample_is_the_open_loop(open_loop, backend):
    ctl = with_inputs(open_loop, RESET_PULSE + [{"name": "drive", "gain": {"CPG2": 5.0}}])
    inst = make_instance(ctl, backend)
    raster = np.concatenate([inst.tick(None).spikes for _ in range(100)])
    assert np.array_equal(raster, make_instance(open_loop, backend).run(100).raster)


def first_spike_after(raster, neuron, update):
    return int(np.flatnonzero(raster[update:, neuron])[0]) + update


def test_a_phase_reset_pulse_shifts_the_oscillator_by_the_same_amount_in_reference_and_numba(open_loop):
    ctl = with_inputs(open_loop, RESET_PULSE)
    trace = [{"left_foot": 1.0 if 40 <= k < 60 else 0.0} for k in range(150)]
    rasters = {b: ticked(make_instance(ctl, b), trace) for b in PY_BACKENDS}
    assert np.array_equal(rasters["reference"], rasters["numba"])
    S = ctl.steps_per_tick
    free = make_instance(open_loop, "numba").run(150).raster
    # the edge is sampled at tick 40, heard at tick 41 (one-tick delay): nothing changes before it
    assert np.array_equal(rasters["numba"][:41 * S], free[:41 * S])
    shift = first_spike_after(free, 0, 41 * S) - first_spike_after(rasters["numba"], 0, 41 * S)
    assert shift > 0  # a depolarising pulse into CPG1 advances its next spike


@pytest.mark.parametrize("backend", PY_BACKENDS)
def test_the_default_sensor_delay_is_one_tick(open_loop, backend):
    sensors = RESET_PULSE + [{"name": "left_hip_angle", "gain": {"CPG2": 0.3}}]
    trace = sensor_trace(120, seed=3)
    delayed = ticked(make_instance(with_inputs(open_loop, sensors), backend), trace)
    immediate = ticked(make_instance(with_inputs(open_loop, sensors, delay_ticks=0), backend), [{}] + trace[:-1])
    assert np.array_equal(delayed, immediate)
    assert not np.array_equal(delayed, make_instance(open_loop, backend).run(120).raster)


def test_reset_forgets_the_samples_and_the_running_pulse(open_loop):
    ctl = with_inputs(open_loop, RESET_PULSE + [{"name": "drive", "gain": {"CPG2": 4.0}}])
    trace = sensor_trace(80, seed=5)
    inst = make_instance(ctl, "numba")
    first = ticked(inst, trace)
    inst.reset()
    assert np.array_equal(ticked(inst, trace), first)


def test_version_1_files_load_unchanged_and_version_2_round_trips(open_loop, tmp_path):
    v1 = open_loop.to_dict()
    assert v1["format_version"] == 1 and "inputs" not in v1
    assert controller_from_dict(copy.deepcopy(v1), "v1.yaml").to_dict() == v1
    ctl = with_inputs(open_loop, RESET_PULSE + [{"name": "left_knee_angle", "gain": {"CPG2": 0.25}}], delay_ticks=2)
    save_controller(ctl, tmp_path / "c.yaml")
    back = load_controller(tmp_path / "c.yaml")
    assert back.to_dict() == ctl.to_dict() and back.inputs == ctl.inputs and back.inputs.delay_ticks == 2
    assert yaml.safe_load((tmp_path / "c.yaml").read_text())["format_version"] == 2


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(format_version=1), "unknown top-level key.*'inputs' \\(sensor inputs need format_version: 2\\)"),
    (lambda d: d["inputs"]["sensors"][0].update(name="left_toe"), "unknown input 'left_toe'"),
    (lambda d: d["inputs"]["sensors"][0]["pulse"]["amplitude"].update(CPG9=1.0), "neuron 'CPG9' is not in the network"),
    (lambda d: d["inputs"]["sensors"][0]["pulse"].update(edge="both"), "edge must be one of rising, falling"),
    (lambda d: d["inputs"]["sensors"][0]["pulse"]["amplitude"].update(CPG1=float("nan")), "finite number"),
    (lambda d: d["inputs"]["sensors"][0]["pulse"].update(seconds=0.03), "exactly one of 'ticks' or 'seconds'"),
    (lambda d: d["inputs"].update(delay_ticks=-1), "delay_ticks must be an integer"),
    (lambda d: d["inputs"]["sensors"].append(dict(d["inputs"]["sensors"][0])), "'left_foot' is defined twice"),
])
def test_bad_inputs_are_refused_with_one_line(open_loop, edit, message):
    data = copy.deepcopy(with_inputs(open_loop, RESET_PULSE).to_dict())
    edit(data)
    with pytest.raises(UserError, match=message) as info:
        controller_from_dict(data, "bad.yaml")
    assert "\n" not in str(info.value) and "bad.yaml" in str(info.value)


def test_pulse_seconds_must_be_whole_ticks(open_loop):
    sensors = [{"name": "left_foot", "pulse": {"edge": "rising", "seconds": 0.06, "amplitude": {"CPG1": 1.0}}}]
    assert with_inputs(open_loop, sensors).inputs.sensors[0].pulse.ticks == 3
    sensors[0]["pulse"]["seconds"] = 0.05
    with pytest.raises(UserError, match="not a whole number"):
        with_inputs(open_loop, sensors)


@pytest.mark.parametrize("sample, message", [
    ({"left_toe": 1.0}, "unknown input 'left_toe'"), ({"left_foot": float("inf")}, "finite number or None"),
    ({"drive": "fast"}, "finite number or None")])
def test_bad_samples_are_refused(open_loop, sample, message):
    inst = make_instance(with_inputs(open_loop, RESET_PULSE), "reference")
    with pytest.raises(UserError, match=message):
        inst.tick(sample)
    with pytest.raises(UserError, match="unknown input"):
        make_instance(open_loop, "reference").tick({"left_toe": 1.0})


def test_float32_reference_equals_float32_numba_with_inputs(open_loop):
    ctl = with_inputs(open_loop, RESET_PULSE + [{"name": "left_hip_angle", "gain": {"CPG2": 0.3}},
                                                {"name": "drive", "gain": {"CPG1": 2.5}}])
    trace = sensor_trace(120, seed=7)
    a = ticked(make_instance(ctl, "reference", "float32"), trace)
    b = ticked(make_instance(ctl, "numba", "float32"), trace)
    assert np.array_equal(a, b)
