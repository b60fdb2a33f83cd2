"""What a controller instance is, whatever its backend: the tick bookkeeping and what ticks produce.

`InstanceBase` is shared by every backend (`cpg.sim.reference`, `cpg.sim.stepper`,
`cpg.firmware.ctypes_backend`); `cpg.sim.backends` makes instances by backend name.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cpg.errors import UserError
from cpg.model.inputs import Inputs, InputState, input_currents, input_names, input_plan, sensor_levels


@dataclass
class Run:
    """What `n` ticks produced. Tick i covers updates first_step + i*S .. first_step + (i+1)*S - 1."""

    first_step: int
    steps_per_tick: int
    h: float
    raster: np.ndarray  # uint8 (n*S, neurons): 1 = fired in that update
    angles_deg: np.ndarray  # (n, joints) scaled readout before the limits
    commands_deg: np.ndarray  # (n, joints) what the servos are sent (inside the limits)
    clamped: np.ndarray  # bool (n, joints): the limits changed the command
    v: np.ndarray | None = None  # (n*S, neurons) after each update, when traces were asked for
    g: np.ndarray | None = None

    @property
    def n_ticks(self) -> int:
        return self.commands_deg.shape[0]

    @property
    def time_s(self) -> np.ndarray:
        """Each command's time from the run's start: the end of its tick."""
        return (np.arange(self.n_ticks) + 1) * (self.steps_per_tick * self.h)

    def table(self, joint_names) -> dict[str, np.ndarray]:
        """The commands as CSV columns: tick, time_s, <joint>_deg."""
        return {"tick": np.arange(self.n_ticks), "time_s": self.time_s,
                **{f"{name}_deg": self.commands_deg[:, k] for k, name in enumerate(joint_names)}}

    def spikes(self) -> tuple[np.ndarray, np.ndarray]:
        """(update, neuron) index arrays, updates counted from the run's start."""
        steps, neurons = np.nonzero(self.raster)
        return steps.astype(np.int64), neurons.astype(np.int64)


@dataclass
class TickOutput:
    tick: int  # ticks since the instance's start-up state
    commands_deg: np.ndarray  # (joints,)
    angles_deg: np.ndarray  # (joints,) before the limits
    clamped: np.ndarray  # bool (joints,)
    spikes: np.ndarray  # uint8 (steps_per_tick, neurons)


def diverged_error(controller, step: int, neuron: int) -> UserError:
    name = controller.network.names[neuron]
    return UserError(f"controller {controller.name!r}: {name} diverged at update {step} "
                     f"(t = {step * controller.network.h:.3f} s): v or g is no longer finite; "
                     f"RK4 is unstable when h*(b + g) exceeds about 2.79")


class InstanceBase:
    """Tick bookkeeping shared by the backends; a backend supplies `_advance`, `state`, `restore`."""

    def __init__(self, controller):
        self.controller = controller
        self.input_vocabulary = input_names(controller.joint_names)
        self.input_plan = input_plan(controller.inputs, controller.network.names) \
            if controller.inputs is not None else None
        self._no_inputs = input_plan(Inputs(()), controller.network.names)
        self.reset()

    def reset(self) -> None:
        self.restore(self.controller.initial_state())
        self.ticks = 0
        self.clamped_total = np.zeros(len(self.controller.joints), dtype=np.int64)
        self.reset_inputs()

    def reset_inputs(self) -> None:
        """No sensor sample yet: the delay line is empty (the first `delay_ticks` ticks hear nothing)."""
        plan = self.input_plan
        if plan is not None:
            self.input_state = InputState.start(plan)
            self.sensor_delay = [np.full(len(plan.names), np.nan) for _ in range(plan.delay_ticks)]
            self._apply_levels(np.full(len(plan.names), np.nan))

    def _check_levels(self, levels: np.ndarray) -> None:
        """What a backend cannot represent of a sample (the fixed-point C: Q16.16 levels)."""

    def _apply_levels(self, levels: np.ndarray) -> None:
        """This tick's levels (nan = absent) -> the backend's external currents: the model's one
        definition (`cpg.model.inputs.input_currents`); the C backend runs its generated copy."""
        self.i_ext, self.input_state = input_currents(self.input_plan, levels, self.input_state, self.dtype)

    def run(self, n_ticks: int, traces: bool = False) -> Run:
        """`n_ticks` ticks at once; ``traces`` keeps v and g after every update (backends that can)."""
        if isinstance(n_ticks, bool) or not isinstance(n_ticks, (int, np.integer)) or n_ticks < 1:
            raise UserError(f"run: the number of ticks must be a positive integer, got {n_ticks!r}")
        first = self.state().step
        self.traces = None
        raster, angles, commands = self._advance(int(n_ticks), traces) if traces else self._advance(int(n_ticks))
        clamped = commands != angles
        self.ticks += int(n_ticks)
        self.clamped_total += clamped.sum(axis=0)
        ctl = self.controller
        v, g = self.traces if self.traces is not None else (None, None)
        return Run(first, ctl.steps_per_tick, ctl.network.h, raster, angles, commands, clamped, v, g)

    def tick(self, sensors=None) -> TickOutput:
        """One servo tick. `sensors`: this tick's sample, input name -> value (None or absent: no
        reading); the network hears it `delay_ticks` ticks later (default 1, as on the robot).
        A controller without inputs ignores the sample (its names are still checked)."""
        plan = self.input_plan
        if plan is None:
            if sensors is not None:
                sensor_levels(self._no_inputs, sensors, self.input_vocabulary)
        else:
            levels = sensor_levels(plan, sensors, self.input_vocabulary)
            self._check_levels(levels)  # when sampled, not when heard: the error names this tick's sample
            self.sensor_delay.append(levels)
            self._apply_levels(self.sensor_delay.pop(0))
        r = self.run(1)
        return TickOutput(self.ticks - 1, r.commands_deg[0], r.angles_deg[0], r.clamped[0], r.raster)
