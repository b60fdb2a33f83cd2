"""Sensor inputs of a controller (format version 2): how a sensor sample becomes input current.

The RedBot's sensors (thesis section 6.1: potentiometer angles on the ADC, binary foot and
shin switches) and a tonic ``drive`` enter the network as the external current i_ext of
dv/dt (`cpg.sim.equations.input_current`: I = synaptic sum + i_ext). Each input maps its
level onto named neurons two ways (docs/controller.md, "Sensor inputs"):

    gain:   i_ext[n] += gain * level                        every tick the level is present
    pulse:  i_ext[n] += amplitude  for `ticks` ticks after the level crosses `threshold`
            on the input's edge (rising: previous < threshold <= level; falling: the reverse)

`input_currents` is the one definition every backend runs (the reference and numba call it;
the generated C repeats it operation for operation: gain terms first, then pulse terms, each in
file order, summed from +0.0). Absent levels (None, or no sample at all) add nothing and detect
no edge: with no sensors the controller is the open-loop one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError

SWITCHES = ("left_foot", "right_foot", "left_shin", "right_shin")
DRIVE = "drive"
EDGES = ("rising", "falling")
#: the robot reads its sensors after a tick and the network sees them in the next one
DEFAULT_DELAY_TICKS = 1
MAX_DELAY_TICKS = 100


def input_names(joint_names: Sequence[str]) -> tuple[str, ...]:
    """Every input a controller with these joints may name: the four switches, each joint's
    measured angle (``<joint>_angle``, degrees) and the tonic ``drive``."""
    return SWITCHES + tuple(f"{j}_angle" for j in joint_names) + (DRIVE,)


@dataclass(frozen=True)
class Pulse:
    edge: str  # "rising" or "falling"
    threshold: float  # the level the edge crosses (0.5 for a 0/1 switch)
    ticks: int  # how many ticks the pulse lasts, counting the tick of the edge
    amplitude: tuple[tuple[str, float], ...]  # (neuron, current) in file order


@dataclass(frozen=True)
class SensorInput:
    name: str
    gain: tuple[tuple[str, float], ...]  # (neuron, current per unit level) in file order
    pulse: Pulse | None = None


@dataclass(frozen=True)
class Inputs:
    sensors: tuple[SensorInput, ...]
    delay_ticks: int = DEFAULT_DELAY_TICKS

    def to_dict(self) -> dict[str, Any]:
        rows = []
        for s in self.sensors:
            row: dict[str, Any] = {"name": s.name}
            if s.gain:
                row["gain"] = {n: float(g) for n, g in s.gain}
            if s.pulse is not None:
                p = s.pulse
                row["pulse"] = {"edge": p.edge, "threshold": float(p.threshold), "ticks": int(p.ticks),
                                "amplitude": {n: float(a) for n, a in p.amplitude}}
            rows.append(row)
        return {"delay_ticks": int(self.delay_ticks), "sensors": rows}


@dataclass(frozen=True)
class InputPlan:
    """`Inputs` as index arrays for a network (what `input_currents` and the C export read)."""

    names: tuple[str, ...]  # the configured inputs, in file order (index k)
    gain_input: np.ndarray  # int64 (G,): term -> input k
    gain_neuron: np.ndarray  # int64 (G,)
    gain: np.ndarray  # float64 (G,)
    pulse_input: np.ndarray  # int64 (P,)
    pulse_neuron: np.ndarray  # int64 (P,)
    amplitude: np.ndarray  # float64 (P,)
    has_pulse: np.ndarray  # bool (K,)
    edge_rising: np.ndarray  # bool (K,)
    threshold: np.ndarray  # float64 (K,)
    ticks: np.ndarray  # int64 (K,)
    n_neurons: int
    delay_ticks: int


def input_plan(inputs: Inputs, neuron_names: Sequence[str]) -> InputPlan:
    index = {n: i for i, n in enumerate(neuron_names)}
    gains = [(k, index[n], g) for k, s in enumerate(inputs.sensors) for n, g in s.gain]
    amplitudes = [(k, index[n], a) for k, s in enumerate(inputs.sensors) if s.pulse is not None
                  for n, a in s.pulse.amplitude]
    pulses = [s.pulse for s in inputs.sensors]

    def column(rows, m, dtype):
        return np.array([r[m] for r in rows], dtype=dtype)

    return InputPlan(
        tuple(s.name for s in inputs.sensors),
        column(gains, 0, np.int64), column(gains, 1, np.int64), column(gains, 2, np.float64),
        column(amplitudes, 0, np.int64), column(amplitudes, 1, np.int64), column(amplitudes, 2, np.float64),
        np.array([p is not None for p in pulses], dtype=bool),
        np.array([p is not None and p.edge == "rising" for p in pulses], dtype=bool),
        np.array([p.threshold if p else 0.0 for p in pulses], dtype=np.float64),
        np.array([p.ticks if p else 0 for p in pulses], dtype=np.int64), len(neuron_names), int(inputs.delay_ticks))


@dataclass
class InputState:
    """What the input term remembers between ticks: each input's last present level (nan: none
    yet) and the ticks its pulse still runs."""

    previous: np.ndarray  # float64 (K,)
    remaining: np.ndarray  # int64 (K,)

    @classmethod
    def start(cls, plan: InputPlan) -> "InputState":
        K = len(plan.names)
        return cls(np.full(K, np.nan), np.zeros(K, dtype=np.int64))


def sensor_levels(plan: InputPlan, sensors: Mapping[str, Any] | None, vocabulary: Sequence[str]) -> np.ndarray:
    """A sample (input name -> value; None or absent = no reading) as one level per configured
    input (nan = absent). Names outside the vocabulary and non-finite values are refused."""
    levels = np.full(len(plan.names), np.nan)
    if sensors is None:
        return levels
    if not isinstance(sensors, Mapping):
        raise UserError(f"tick(sensors): a mapping input name -> value, got {type(sensors).__name__}")
    where = {n: k for k, n in enumerate(plan.names)}
    for name, value in sensors.items():
        if name not in vocabulary:
            raise UserError(f"tick(sensors): unknown input {name!r}; inputs are {', '.join(vocabulary)}")
        if value is None:
            continue
        if isinstance(value, bool):
            value = float(value)
        if not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
            raise UserError(f"tick(sensors): input {name!r} must be a finite number or None, got {value!r}")
        if name in where:
            levels[where[name]] = float(value)
    return levels


def input_currents(plan: InputPlan, levels: np.ndarray, state: InputState, dtype=np.float64):
    """One tick's external current per neuron from this tick's levels (nan = absent).

    Returns (i_ext in `dtype`, the next InputState). Edges first (a pulse starts on the tick of
    its edge), then i_ext[n] = +0.0, + gain * level over the gain terms, + amplitude over the
    terms of running pulses, each in file order; then every running pulse has one tick less."""
    T = np.dtype(dtype).type
    previous, remaining = state.previous.copy(), state.remaining.copy()
    present = ~np.isnan(levels)
    for k in range(len(plan.names)):
        if not present[k]:
            continue
        if plan.has_pulse[k] and not math.isnan(previous[k]):
            lvl, prev, thr = T(levels[k]), T(previous[k]), T(plan.threshold[k])
            edge = (prev < thr <= lvl) if plan.edge_rising[k] else (lvl < thr <= prev)
            if edge:
                remaining[k] = plan.ticks[k]
        previous[k] = levels[k]
    i_ext = [T(0.0)] * plan.n_neurons
    for t in range(plan.gain.shape[0]):
        k = plan.gain_input[t]
        if present[k]:
            n = plan.gain_neuron[t]
            i_ext[n] = i_ext[n] + T(plan.gain[t]) * T(levels[k])
    for t in range(plan.amplitude.shape[0]):
        k = plan.pulse_input[t]
        if remaining[k] > 0:
            n = plan.pulse_neuron[t]
            i_ext[n] = i_ext[n] + T(plan.amplitude[t])
    remaining = np.maximum(remaining - 1, 0)
    return np.array(i_ext, dtype=dtype), InputState(previous, remaining)


# --- the file section (docs/controller.md, "Sensor inputs") ---

def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UserError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _neuron_currents(raw: Any, where: str, neurons: Sequence[str]) -> tuple[tuple[str, float], ...]:
    if not isinstance(raw, Mapping) or not raw:
        raise UserError(f"{where} must be a non-empty mapping neuron -> current")
    out = []
    for n, value in raw.items():
        if n not in neurons:
            raise UserError(f"{where}: neuron {n!r} is not in the network")
        out.append((str(n), _number(f"{where}: {n}", value)))
    return tuple(out)


def _pulse_from_dict(raw: Any, where: str, neurons: Sequence[str], servo_tick_s: float) -> Pulse:
    if not isinstance(raw, Mapping):
        raise UserError(f"{where} must be a mapping with edge, amplitude and ticks or seconds")
    unknown = sorted(set(raw) - {"edge", "threshold", "ticks", "seconds", "amplitude"})
    if unknown:
        raise UserError(f"{where}: unknown field(s) {', '.join(map(repr, unknown))}")
    edge = raw.get("edge")
    if edge not in EDGES:
        raise UserError(f"{where}: edge must be one of {', '.join(EDGES)}, got {edge!r}")
    threshold = _number(f"{where}: threshold", raw.get("threshold", 0.5))
    if ("ticks" in raw) == ("seconds" in raw):
        raise UserError(f"{where}: give the pulse's length as exactly one of 'ticks' or 'seconds'")
    if "ticks" in raw:
        ticks = raw["ticks"]
        if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
            raise UserError(f"{where}: ticks must be an integer >= 1, got {ticks!r}")
    else:
        seconds = _number(f"{where}: seconds", raw["seconds"])
        steps = seconds / servo_tick_s
        if not (steps >= 1 - 1e-9 and abs(steps - round(steps)) < 1e-9):
            raise UserError(f"{where}: seconds = {seconds!r} is not a whole number (>= 1) of servo ticks "
                            f"({servo_tick_s:g} s)")
        ticks = int(round(steps))
    if "amplitude" not in raw:
        raise UserError(f"{where}: missing field 'amplitude'")
    return Pulse(edge, threshold, int(ticks), _neuron_currents(raw["amplitude"], f"{where}: amplitude", neurons))


def inputs_from_dict(raw: Any, source: str, neurons: Sequence[str], joint_names: Sequence[str],
                     servo_tick_s: float) -> Inputs:
    """Parse and validate a controller file's ``inputs`` section (format version 2)."""
    where = f"{source}: inputs"
    if not isinstance(raw, Mapping):
        raise UserError(f"{where} must be a mapping with 'sensors' (and optionally 'delay_ticks')")
    unknown = sorted(set(raw) - {"sensors", "delay_ticks"})
    if unknown:
        raise UserError(f"{where}: unknown field(s) {', '.join(map(repr, unknown))}")
    delay = raw.get("delay_ticks", DEFAULT_DELAY_TICKS)
    if isinstance(delay, bool) or not isinstance(delay, int) or not 0 <= delay <= MAX_DELAY_TICKS:
        raise UserError(f"{where}: delay_ticks must be an integer in 0..{MAX_DELAY_TICKS}, got {delay!r}")
    rows = raw.get("sensors")
    if not isinstance(rows, list) or not rows:
        raise UserError(f"{where}: 'sensors' must be a non-empty list")
    vocabulary = input_names(joint_names)
    seen: set[str] = set()
    sensors = []
    for k, row in enumerate(rows):
        at = f"{where}: sensor {k}"
        if not isinstance(row, Mapping):
            raise UserError(f"{at} must be a mapping")
        unknown = sorted(set(row) - {"name", "gain", "pulse"})
        if unknown:
            raise UserError(f"{at}: unknown field(s) {', '.join(map(repr, unknown))}")
        name = row.get("name")
        if name not in vocabulary:
            raise UserError(f"{at}: unknown input {name!r}; inputs are {', '.join(vocabulary)}")
        if name in seen:
            raise UserError(f"{where}: input {name!r} is defined twice")
        seen.add(name)
        at = f"{where}: {name}"
        if row.get("gain") is None and row.get("pulse") is None:
            raise UserError(f"{at}: needs a 'gain' or a 'pulse'")
        gain = _neuron_currents(row["gain"], f"{at}: gain", neurons) if row.get("gain") is not None else ()
        pulse = _pulse_from_dict(row["pulse"], f"{at}: pulse", neurons, servo_tick_s) \
            if row.get("pulse") is not None else None
        sensors.append(SensorInput(name, gain, pulse))
    return Inputs(tuple(sensors), int(delay))
