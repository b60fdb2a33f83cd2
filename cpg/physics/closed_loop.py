"""A controller that feels the ground: its sensors read from the contact model every tick (issue 22 items 1, 5, 6).

`run_closed_loop` runs a controller (`cpg.model.controller.Controller`, format 1 or 2) inside
`Simulator.run`'s one stepping loop (its `on_tick` callback: the same servo law, PWM frames,
disturbance and fall rule as an open-loop run, no second copy of the loop). Per 20 ms tick k:

- tick 0: `inst.tick({"drive": level})` (or `tick()` without a drive): no physics has run yet, so
  there is no reading; its command is the start pose (as `controller_commands`' first row);
- tick k >= 1: the sensors are read (`cpg.physics.sensors.SensorReader`) from the state after tick
  k - 1's last step, the drive level is added, `inst.tick(sample)` computes command k, and that
  command drives the servos for tick k. The instance's own `delay_ticks` (default 1) then delays
  what the network hears, as on the robot.

Time axis as `controller_commands`: command k acts from (k + 1) servo ticks (t0 = one tick); the
drive callable is asked at that time. A controller without inputs ignores its samples, so
`run_closed_loop` of an open-loop controller is `Simulator.run` of its commands, bit for bit
(tests/test_physics_closed_loop.py); so are a closed loop's own commands replayed open loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from cpg.errors import UserError
from cpg.model.inputs import input_names
from cpg.robot import JOINTS

from .sensors import SAMPLE_NAMES, SensorReader, SensorSettings, levels_of
from .simulate import Commands, Disturbance, Simulator, Trajectory

#: the sample's columns (`ClosedLoopRun.sensor_levels`): `cpg.model.inputs.input_names(JOINTS)`
INPUT_NAMES = input_names(JOINTS)


@dataclass
class ClosedLoopRun:
    """What a closed-loop run produced, on the commands' tick axis (row k = tick k)."""

    trajectory: Trajectory  # as Simulator.run's: cpg.physics.metrics and the verdict read it unchanged
    commands: Commands  # what the controller commanded (the ticks simulated)
    sensor_levels: np.ndarray  # (ticks, len(input_names)) the sample given to tick k (NaN: no reading)
    input_names: tuple[str, ...]
    input_currents: np.ndarray  # (ticks, neurons) the external current during tick k (NaN: the backend does not expose it)
    neuron_names: tuple[str, ...]
    raster: np.ndarray  # uint8 (ticks * steps_per_tick, neurons): 1 = the neuron fired in that network update
    steps_per_tick: int  # network updates per servo tick
    h_s: float  # the network's update step (s)
    adc_counts: np.ndarray  # int64 (ticks, 4) the counts tick k's angles were decoded from (after the sensor delay; -1 at tick 0)
    switch_bits: np.ndarray  # int64 (ticks,) the switch bits of tick k's sample (SWITCHES order; -1 at tick 0)

    @property
    def ticks(self) -> int:
        return len(self.commands.angles_deg)

    @property
    def sensor_t_s(self) -> np.ndarray:
        """When tick k's sample was read: the start of its tick (t0 + k tick)."""
        return self.commands.t0_s + self.commands.tick_s * np.arange(self.ticks)

    def spikes(self) -> tuple[np.ndarray, np.ndarray]:
        """(update, neuron) index arrays, updates counted from the run's start (as `cpg.sim.instance.Run.spikes`)."""
        steps, neurons = np.nonzero(self.raster)
        return steps.astype(np.int64), neurons.astype(np.int64)


def drive_level(drive, t_s: float) -> float | None:
    """The tonic drive at `t_s`: None (no drive input given), a constant, or a callable of time; checked finite."""
    if drive is None:
        return None
    value = drive(t_s) if callable(drive) else drive
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
        raise UserError(f"closed loop: the drive must be a finite number (or a function of time giving one), got {value!r} at {t_s:g} s")
    return float(value)


def checked_controller(controller, tick_s: float | None = None):
    """The controller's JOINTS order, refusing one without the robot's four joints (or of another servo tick)."""
    missing = [j for j in JOINTS if j not in controller.joint_names]
    if missing:
        raise UserError(f"closed loop: controller {controller.name!r} has no joint(s) {', '.join(missing)} "
                        f"(it has {', '.join(controller.joint_names)})")
    if tick_s is not None and abs(controller.servo_tick_s - tick_s) > 1e-12:
        raise UserError(f"closed loop: controller servo tick {controller.servo_tick_s!r} s, the physics ticks every {tick_s!r} s")
    return [controller.joint_names.index(j) for j in JOINTS]


class _Loop:
    """One instance ticked with its samples; the per-tick records."""

    def __init__(self, sim: Simulator, controller, sensors: SensorSettings, drive, backend: str, n_ticks: int):
        from cpg.sim.backends import make_instance

        self.order = checked_controller(controller)
        self.inst = make_instance(controller, backend=backend)
        self.reader = SensorReader(sim, sensors)
        self.drive, self.tick_s = drive, controller.servo_tick_s
        n = controller.network.n
        self.levels = np.full((n_ticks, len(INPUT_NAMES)), np.nan)
        self.currents = np.full((n_ticks, n), np.nan)
        self.raster = np.zeros((n_ticks * controller.steps_per_tick, n), dtype=np.uint8)
        self.S = controller.steps_per_tick
        self.adc = np.full((n_ticks, len(JOINTS)), -1, dtype=np.int64)
        self.bits = np.full(n_ticks, -1, dtype=np.int64)

    def tick(self, k: int, d) -> np.ndarray:
        sample = {}
        if d is not None:  # SensorReader.read, keeping the counts
            adc, bits = self.reader.read_counts(d)
            sample = dict(zip(SAMPLE_NAMES, levels_of(adc, bits).tolist()))
            self.adc[k], self.bits[k] = adc, bits
        level = drive_level(self.drive, self.tick_s * (k + 1))
        if level is not None:
            sample["drive"] = level
        out = self.inst.tick(sample or None)
        self.levels[k] = [sample.get(name, np.nan) for name in INPUT_NAMES]
        i_ext = getattr(self.inst, "i_ext", None)
        if i_ext is not None:
            self.currents[k] = i_ext
        self.raster[k * self.S:(k + 1) * self.S] = out.spikes
        return out.commands_deg[self.order]


def run_closed_loop(sim: Simulator, controller, *, duration_s: float, sensors: SensorSettings = SensorSettings(),
                    drive: float | Callable[[float], float] | None = None, disturbance: Disturbance | None = None,
                    backend: str = "numba", fall_hip_height_m: float = 0.1, fall_pitch_rad: float = 1.0,
                    stop_after_fall_s: float | None = None) -> ClosedLoopRun:
    """Run `controller` for `duration_s` in the contact model with its sensors fed back (see the module docstring)."""
    tick_s = controller.servo_tick_s
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s)):
        raise UserError(f"closed loop: duration_s must be a number of seconds, got {duration_s!r}")
    n = int(round(duration_s / tick_s))
    if n < 1:
        raise UserError(f"closed loop: {duration_s!r} s is less than one servo tick ({tick_s:g} s)")
    loop = _Loop(sim, controller, sensors, drive, backend, n)
    first = loop.tick(0, None)
    commands = Commands(np.tile(first, (n, 1)), tick_s, t0_s=tick_s)
    traj = sim.run(commands, fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad, disturbance=disturbance,
                   stop_after_fall_s=stop_after_fall_s, on_tick=loop.tick)
    ticks = len(traj.t_s) // traj.steps_per_tick
    ran = Commands(commands.angles_deg[:ticks].copy(), tick_s, t0_s=tick_s)
    return ClosedLoopRun(traj, ran, loop.levels[:ticks], INPUT_NAMES, loop.currents[:ticks],
                         tuple(controller.network.names), loop.raster[:ticks * loop.S], loop.S,
                         controller.network.h, loop.adc[:ticks], loop.bits[:ticks])


# the phase-response curve (issue 22 item 4) ---------------------------------------------------------------------------

@dataclass
class PhaseResponse:
    """Per push phase: when the push began, the phase shift it left (periods, + = advanced; NaN: fell), whether it fell."""

    phase: np.ndarray  # (P,) fraction of the period after `push_after_s` at which the push began
    push_at_s: np.ndarray  # (P,) on the run's time axis
    shift_periods: np.ndarray  # (P,)
    fell: np.ndarray  # (P,) bool
    period_s: float
    reference_fell: bool  # the unperturbed run fell (then every shift is NaN)


def upward_crossings(t_s: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times where x - mean(x) crosses zero upwards (linear interpolation between samples)."""
    y = np.asarray(x, dtype=np.float64) - float(np.mean(x))
    k = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    return t_s[k] + (t_s[k + 1] - t_s[k]) * (-y[k] / (y[k + 1] - y[k]))


def phase_shift(reference_s: np.ndarray, perturbed_s: np.ndarray, after_s: float, period_s: float) -> float:
    """Mean phase shift (periods, + = advanced) of the perturbed crossings after `after_s` against the reference's:
    each perturbed crossing against the nearest reference crossing, wrapped to [-0.5, 0.5); NaN without crossings."""
    later = perturbed_s[perturbed_s > after_s]
    if not len(later) or not len(reference_s):
        return float("nan")
    nearest = reference_s[np.abs(reference_s[None, :] - later[:, None]).argmin(axis=1)]
    shift = (nearest - later) / period_s
    return float(np.mean((shift + 0.5) % 1.0 - 0.5))


def phase_response(sim: Simulator, controller, *, period_s: float, push: Disturbance, push_after_s: float, phases: int = 8,
                   measure_after_periods: float = 2.0, measure_periods: int = 3, sensors: SensorSettings = SensorSettings(),
                   drive=None, joint: str = "left_hip", fall_hip_height_m: float = 0.1, fall_pitch_rad: float = 1.0,
                   nthread: int = 1, backend: str = "numba") -> PhaseResponse:
    """The phase-response curve of a controller in the contact model: `push` (its impulse and duration; its own time is
    ignored) begun at each of `phases` phases of the period after `push_after_s`, and the shift of `joint`'s command
    upward mean crossings `measure_after_periods` periods after the push, over `measure_periods` periods, against the
    unperturbed run. All runs in one batch (`BatchEvaluator`, a push per member), each member bit for bit
    `run_closed_loop` with its push."""
    from .batch import BatchEvaluator, ControllerPopulation

    if isinstance(phases, bool) or not isinstance(phases, int) or phases < 1:
        raise UserError(f"phase response: phases must be an integer >= 1, got {phases!r}")
    if not (math.isfinite(period_s) and period_s > 0):
        raise UserError(f"phase response: period_s must be > 0, got {period_s!r}")
    if joint not in JOINTS:
        raise UserError(f"phase response: joint {joint!r} is not one of {', '.join(JOINTS)}")
    tick = controller.servo_tick_s
    phase = np.arange(phases) / phases
    at = push_after_s + phase * period_s
    duration = push_after_s + (1.0 + measure_after_periods + measure_periods) * period_s
    ticks = int(math.ceil(duration / tick - 1e-9))
    pushes = [None] + [Disturbance(push_n_s=push.push_n_s, push_at_s=float(a), push_duration_s=push.push_duration_s,
                                   slope_deg=push.slope_deg) for a in at]
    pop = ControllerPopulation([controller] * len(pushes), sensors=sensors, drive=drive, backend=backend, tick_s=tick)
    with BatchEvaluator(sim, nthread=nthread) as batch:
        res = batch.evaluate(controller=pop, initial_deg=pop.initial_deg, ticks=ticks, tick_s=tick, t0_s=tick,
                             disturbance=pushes, fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad)
    t = tick + tick * np.arange(ticks)  # when each command starts to act
    j = JOINTS.index(joint)
    crossings = [upward_crossings(t, res.commands_deg[i, :, j]) for i in range(len(pushes))]
    shifts = np.full(phases, np.nan)
    fell = res.fell[1:]
    for k in range(phases):
        if not fell[k] and not res.fell[0]:
            start = at[k] + measure_after_periods * period_s
            window = crossings[k + 1][crossings[k + 1] <= start + measure_periods * period_s]
            shifts[k] = phase_shift(crossings[0], window, start, period_s)
    return PhaseResponse(phase, at, shifts, fell, float(period_s), bool(res.fell[0]))
