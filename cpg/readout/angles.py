"""Network spikes -> joint angles: signed spike sums, the low-pass filter, scaling.

What drives each joint (a `JointMapping`: summed spike trains and gains, filter, angle range,
its file layout and sign convention) is a description and lives in `cpg.model.readout`; this
module runs it over a network's spikes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numba as nb
import numpy as np

from cpg.errors import UserError
from cpg.model.network import Network
from cpg.model.readout import JointMapping
from cpg.readout.filter import lowpass, scale
from cpg.sim.kernel import SimResult, simulate


def summed_signals(raster: np.ndarray, gains: np.ndarray) -> np.ndarray:
    """sum_k gains[p, k] * raster[p, :, k] for P members (P, S, K) -> (P, S), terms added in order.

    The one summer: `joint_signals`, the human fitness and the controller backends add the
    same terms in the same order, so their sums agree bit for bit.
    """
    raster = np.ascontiguousarray(raster)  # one memory layout, one compiled `_summed`
    gains = np.ascontiguousarray(gains, dtype=np.float64)
    if raster.ndim != 3 or gains.shape != (raster.shape[0], raster.shape[2]):
        raise UserError(f"summed_signals: raster (P, S, K) and gains (P, K) expected, got {raster.shape} and {gains.shape}")
    return _summed(raster, gains)


@nb.njit(cache=True, inline="always", error_model="numpy")
def summed_sample(raster, p, s, first, gains):  # pragma: no cover - compiled
    """((0 + g0 r0) + g1 r1) + ... for member p at step s, the terms in raster columns first, first + 1, ...:
    the one order of the summer's additions (compiled callers that read a raster in place use it)."""
    acc = 0.0
    for k in range(gains.shape[1]):
        acc += gains[p, k] * np.float64(raster[p, s, first + k])
    return acc


@nb.njit(cache=True, error_model="numpy")
def _summed(raster, gains):  # pragma: no cover - compiled
    """out[p, s] = `summed_sample`: numpy's term-by-term sum, without its temporaries."""
    P, S, _ = raster.shape
    out = np.zeros((P, S))
    for p in range(P):
        for s in range(S):
            out[p, s] = summed_sample(raster, p, s, 0, gains)
    return out


def joint_signals(raster: np.ndarray, names: Sequence[str], mapping: JointMapping) -> dict[str, np.ndarray]:
    """Signed sums of spike trains, one per joint; raster is (steps, neurons) 0/1."""
    index = {n: i for i, n in enumerate(names)}
    out = {}
    for j in mapping.joints:
        for neuron, _ in j.terms:
            if neuron not in index:
                raise UserError(f"joint {j.name!r}: neuron {neuron!r} is not in the network")
        cols = [index[neuron] for neuron, _ in j.terms]
        gains = np.array([[gain for _, gain in j.terms]])
        out[j.name] = summed_signals(raster[None][:, :, cols], gains)[0]
    return out


@dataclass
class AngleRun:
    """Everything a run from spikes to angles produced, at the 2 ms step."""

    t: np.ndarray  # (S,) s
    result: SimResult
    signals: dict[str, np.ndarray]
    filtered: dict[str, np.ndarray]
    angles: dict[str, np.ndarray]  # degrees

    def servo_samples(self, start_s: float, duration_s: float, tick_s: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Angles every `tick_s` (the servo tick) in [start_s, start_s + duration_s); time from 0."""
        if not (_is_real(start_s) and math.isfinite(start_s) and start_s >= 0):
            raise UserError(f"servo samples: start must be a finite number >= 0 s, got {start_s!r}")
        if not (_is_real(duration_s) and math.isfinite(duration_s) and duration_s > 0):
            raise UserError(f"servo samples: duration must be a finite number > 0 s, got {duration_s!r}")
        n = int(math.floor(duration_s / tick_s + 1e-9))
        if n == 0:
            raise UserError(
                f"servo samples: duration {duration_s} s is shorter than one servo tick ({tick_s} s); no samples")
        if self.t.size < 2:
            raise UserError(f"run too short for {duration_s} s of samples from {start_s} s")
        h = self.t[1] - self.t[0]
        stride = int(round(tick_s / h))
        k0 = int(round(start_s / h))
        idx = k0 + stride * np.arange(n)
        if idx[-1] >= self.t.size:
            raise UserError(f"run too short for {duration_s} s of samples from {start_s} s")
        return idx * h - start_s, {k: v[idx] for k, v in self.angles.items()}


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def check_run_window(duration_s: float, scale_from_s: float = 0.0, *, duration_name: str = "duration_s",
                     scale_name: str = "scale_from_s") -> None:
    """A run length that is a finite number > 0 s and a scaling start with 0 <= scale_from_s < duration_s."""
    if not (_is_real(duration_s) and math.isfinite(duration_s) and duration_s > 0):
        raise UserError(f"{duration_name} must be a finite number > 0 s, got {duration_s!r}")
    if not (_is_real(scale_from_s) and math.isfinite(scale_from_s) and 0 <= scale_from_s < duration_s):
        raise UserError(f"{scale_name} must be a finite number with 0 <= {scale_name} < {duration_name} "
                        f"({duration_s!r} s), got {scale_from_s!r}")


def angles_from_raster(
    raster: np.ndarray, names: Sequence[str], mapping: JointMapping, h: float, scale_from_s: float = 0.0
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(signals, filtered, angles); the scale is set by the samples at t >= scale_from_s
    so the start-up transient does not dictate the steady-state range."""
    if not (_is_real(scale_from_s) and math.isfinite(scale_from_s) and scale_from_s >= 0):
        raise UserError(f"scale_from_s must be a finite number >= 0 s, got {scale_from_s!r}")
    signals = joint_signals(raster, names, mapping)
    k0 = int(round(scale_from_s / h))
    if k0 >= raster.shape[0]:
        raise UserError(f"scale_from_s = {scale_from_s} s is beyond the end of the run")
    filtered, angles = {}, {}
    for j in mapping.joints:
        y = lowpass(signals[j.name], h, j.filter)
        filtered[j.name] = y
        angles[j.name] = scale(y, j.min_angle, j.max_angle, reference=y[k0:])
    return signals, filtered, angles


def run_angles(net: Network, mapping: JointMapping, duration_s: float, scale_from_s: float = 0.0,
               result: SimResult | None = None) -> AngleRun:
    """Simulate `net` and turn its spikes into joint angles.

    A `result` of an earlier simulation of `net` is reused instead of simulating again,
    e.g. to compare filters on the same spikes (`duration_s` is then ignored).
    """
    mapping.check_against(net)
    if result is None:
        check_run_window(duration_s, scale_from_s)
        result = simulate(net, duration_s)
    signals, filtered, angles = angles_from_raster(result.raster[0], net.names, mapping, net.h, scale_from_s)
    t = np.arange(result.raster.shape[1]) * net.h
    return AngleRun(t, result, signals, filtered, angles)


def record_controller_run(run, ctl, mcap_path, rrd_path, metadata: Mapping[str, str], geometry=None,
                          source: str = "sim") -> None:
    """A controller run (`cpg.sim.instance.Run`) on one timeline: spikes at every update, v and g
    if the run kept them, the joint commands at the servo ticks and, with both legs' hip and
    knee, the feet and the stick figure. Time 0 is the run's start."""
    from cpg.record import Recorder
    from cpg.robot import Geometry, pose

    h = ctl.network.h
    names = ctl.network.names
    steps, neurons = run.spikes()
    commands = {name: run.commands_deg[:, k] for k, name in enumerate(ctl.joint_names)}
    t = run.time_s
    with Recorder(mcap_path=mcap_path, rrd_path=rrd_path, source=source, metadata=dict(metadata),
                  geometry=geometry) as rec:
        rec.log_spikes(steps * h, neurons, names)
        if run.v is not None:
            rec.log_traces(np.arange(run.raster.shape[0]) * h, run.v, run.g, names)
        rec.log_joint_angles(t, commands)
        if not set(LEG_JOINTS) <= set(commands):
            return
        legs = pose(*(commands[j] for j in LEG_JOINTS), geometry or Geometry())
        rec.log_scalars(t, f"/{source}/feet", {
            "left_foot_x_m": legs.left.foot[:, 0], "left_foot_y_m": legs.left.foot[:, 1],
            "right_foot_x_m": legs.right.foot[:, 0], "right_foot_y_m": legs.right.foot[:, 1],
            "hip_height_m": legs.hip_height}, units="m")
        rec.log_stick_figure(t, {"left": legs.left.stick(), "right": legs.right.stick()})


#: Joints a run needs for the stick figure.
LEG_JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
