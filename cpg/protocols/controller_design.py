"""Design time: a network and its joint mapping become a controller with frozen calibration.

1. Calibrate: simulate from rest, filter each joint's summed spikes, and take the scale's
   divisors from a window of that run (the fitness' second period for the human
   controller, the settled periods for the Canonical application). A joint may borrow
   another joint's divisors (the human right leg uses the left leg's, as the fitness did).
2. Start-up: run the calibrated controller from rest to a tick boundary after the
   transient and record its whole state there. A `warm` controller starts from that
   state, so its first command is already on the steady trajectory: no servo is driven
   outside its range by the start-up transient (docs/controller.md, "Start-up").
The design run is the same arithmetic the instances run afterwards, so a warm instance
continues the design run bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from cpg.errors import UserError
from cpg.model.controller import SERVO_TICK_S, Controller, JointReadout
from cpg.model.network import Network
from cpg.model.readout import Joint, JointMapping
from cpg.readout.angles import joint_signals
from cpg.readout.filter import lowpass
from cpg.readout.scaling import apply_scale, calibrate
from cpg.sim.backends import make_instance
from cpg.sim.kernel import simulate


@dataclass(frozen=True)
class Limits:
    """Mechanical joint limits by joint kind (the joint name's last word: hip, knee)."""

    by_kind: Mapping[str, tuple[float, float]]

    @classmethod
    def from_config(cls, section: Mapping[str, Any]) -> "Limits":
        return cls({kind: (float(lo), float(hi)) for kind, (lo, hi) in section["joint_limits_deg"].items()})

    def of(self, joint: str, range_deg: tuple[float, float]) -> tuple[float, float]:
        """The limits of `joint`, widened to its design range where the data ask for more
        (e.g. a human knee that bends past the RedBot default of 120 deg)."""
        kind = joint.rsplit("_", 1)[-1]
        if kind not in self.by_kind:
            raise UserError(f"joint {joint!r}: no joint limits for kind {kind!r} (have {', '.join(self.by_kind)})")
        lo, hi = self.by_kind[kind]
        return min(lo, range_deg[0]), max(hi, range_deg[1])


def design_controller(
    net: Network,
    mapping: JointMapping,
    limits: Limits,
    window_steps: tuple[int, int],
    warm_start_ticks: int | None,
    *,
    reference: Mapping[str, str] | None = None,
    servo_tick_s: float = SERVO_TICK_S,
    name: str | None = None,
    provenance: Mapping[str, Any] | None = None,
) -> Controller:
    """The controller of `net` + `mapping`, scaled on updates window_steps[0] .. window_steps[1]-1.

    ``reference``: joint -> the joint whose window sets its divisors (default: itself).
    ``warm_start_ticks``: record the start-up state after this many ticks from rest
    (None: a cold controller that starts from rest).
    """
    k0, k1 = window_steps
    if not 0 <= k0 < k1:
        raise UserError(f"calibration window {window_steps} must satisfy 0 <= start < stop")
    mapping.check_against(net)
    n_steps = k1
    if warm_start_ticks is not None:
        steps_per_tick = int(round(servo_tick_s / net.h))
        n_steps = max(n_steps, warm_start_ticks * steps_per_tick)
    raster = simulate(net, n_steps=n_steps).raster[0]
    signals = joint_signals(raster, net.names, mapping)
    filtered = {j.name: lowpass(signals[j.name], net.h, j.filter) for j in mapping.joints}
    reference = dict(reference or {})
    joints = []
    for j in mapping.joints:
        ref = reference.get(j.name, j.name)
        if ref not in filtered:
            raise UserError(f"joint {j.name!r}: calibration reference {ref!r} is not a joint of the mapping")
        positive, negative = calibrate(filtered[ref][k0:k1])
        rng = (j.min_angle, j.max_angle)
        joints.append(JointReadout(j.name, j.terms, j.filter, rng, positive, negative, limits.of(j.name, rng)))
    h = net.h
    calibration = {"window_s": [k0 * h, k1 * h], "window_steps": [int(k0), int(k1)],
                   **({"reference": reference} if reference else {})}
    ctl = Controller(net, tuple(joints), servo_tick_s, "cold", None, name or net.name, calibration,
                     dict(provenance or {}))
    if warm_start_ticks is None:
        return ctl
    if warm_start_ticks < 1:
        raise UserError(f"warm_start_ticks must be >= 1, got {warm_start_ticks}")
    inst = make_instance(ctl, "numba")
    inst.run(int(warm_start_ticks))
    return replace(ctl, startup="warm", state=inst.state())


@dataclass
class BatchRun:
    """A controller run from rest as one batch (kernel + batched readout), every update kept."""

    raster: np.ndarray  # uint8 (steps, neurons)
    angles_deg: dict[str, np.ndarray]  # scaled readout at every update, before the limits
    v: np.ndarray | None
    g: np.ndarray | None


def batch_run(ctl: Controller, n_steps: int, traces: bool = False) -> BatchRun:
    """`ctl` from rest for `n_steps` updates through the batched path the GA uses.

    Its values at the ticks' last updates are the commands a cold instance gives (tested bit
    for bit); the design-time analyses (fitness MSE of the combined run, leg shift) use it.
    """
    net = ctl.network
    result = simulate(net, n_steps=n_steps, traces=traces)
    raster = result.raster[0]
    mapping = JointMapping(tuple(Joint(j.name, j.terms, *j.range_deg, j.filter) for j in ctl.joints))
    signals = joint_signals(raster, net.names, mapping)
    angles = {j.name: apply_scale(lowpass(signals[j.name], net.h, j.filter), *j.range_deg, j.positive, j.negative)
              for j in ctl.joints}
    return BatchRun(raster, angles, result.v[0] if traces else None, result.g[0] if traces else None)


def warm_start_ticks(section: Mapping[str, Any], period_s: float) -> int | None:
    """The config's start-up policy as `design_controller`'s argument (None = cold)."""
    if section["startup"] == "cold":
        return None
    return ticks_after(float(section["warm_start_periods"]) * period_s, float(section["servo_tick_s"]))


def ticks_after(seconds: float, servo_tick_s: float = SERVO_TICK_S) -> int:
    """The first whole tick count at or after `seconds`."""
    return max(1, int(math.ceil(seconds / servo_tick_s - 1e-9)))


@dataclass(frozen=True)
class StartupMeasure:
    """How a cold start compares with the warm start of the same controller."""

    cold_clamped: dict[str, int]  # commands the limits changed, per joint, over the run
    warm_clamped: dict[str, int]
    cold_outside_range: dict[str, int]  # scaled angles outside range_deg (before the limits)
    cold_settling_s: float  # end of the last tick whose cold-start angle left range_deg by > tol
    cold_peak_deg: dict[str, tuple[float, float]]  # min and max scaled angle from a cold start
    warm_max_clip_deg: float  # largest amount the limits cut off a command, from the file's start-up
    cold_max_clip_deg: float


def measure_startup(ctl: Controller, n_ticks: int, tol_deg: float = 1.0) -> StartupMeasure:
    """Run `ctl` from rest and from its warm state for `n_ticks` and count what the limits did."""
    cold = make_instance(ctl.with_startup("cold"), "numba").run(n_ticks)
    warm = make_instance(ctl, "numba").run(n_ticks) if ctl.startup == "warm" else cold
    names = ctl.joint_names
    lo = np.array([j.range_deg[0] for j in ctl.joints])
    hi = np.array([j.range_deg[1] for j in ctl.joints])
    outside = (cold.angles_deg < lo - tol_deg) | (cold.angles_deg > hi + tol_deg)
    bad_ticks = np.flatnonzero(outside.any(axis=1))
    settling = float(cold.time_s[bad_ticks[-1]]) if bad_ticks.size else 0.0
    return StartupMeasure(
        cold_clamped={n: int(c) for n, c in zip(names, cold.clamped.sum(axis=0))},
        warm_clamped={n: int(c) for n, c in zip(names, warm.clamped.sum(axis=0))},
        cold_outside_range={n: int(c) for n, c in zip(names, outside.sum(axis=0))},
        cold_settling_s=settling,
        cold_peak_deg={n: (float(cold.angles_deg[:, k].min()), float(cold.angles_deg[:, k].max()))
                       for k, n in enumerate(names)},
        warm_max_clip_deg=float(np.max(np.abs(warm.angles_deg - warm.commands_deg))),
        cold_max_clip_deg=float(np.max(np.abs(cold.angles_deg - cold.commands_deg))),
    )
