"""Per-joint filter design on a network's own spike trains (the thesis' method, docs/model.md#the-filter, made explicit).

The thesis read fc1 off the power spectrum and then tuned fc2, A and B by hand for a
smooth output (table15, for ITS stage-1/2 neurons). With other neurons the same filters
can ripple or shift the joints' relative timing, because the adaptive first stage's lag
depends on the spike intervals (RC1 grows with `lasttime`). This module repeats the
tuning as a deterministic grid search with two stated goals:

1. smooth: no spurious direction reversal of the 20 ms servo samples (`filter.ripple`);
2. timing-faithful: every joint's angle lags its *command wave* by the same amount, so
   the timing the network encodes in its burst onsets reaches the joints unchanged.

A joint's command wave is +1 from the burst onset of a positive-gain neuron (flexor of
the hip, extensor of the knee) to the next onset of a negative-gain neuron, -1 after
it: the joint is told to move one way at one onset and the other way at the next. The
common lag is set by a reference filter on a reference joint (table15's hip filter on
the hip: the thesis' smoothing of half-period bursts like ours).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.analysis.bursts import burst_onsets
from cpg.analysis.gait import fundamental_phase_deg
from cpg.errors import UserError
from cpg.model.readout import FilterParams, Joint
from cpg.readout.filter import lowpass, ripple, scale


@dataclass(frozen=True)
class FilterGrid:
    """The candidates: every combination of fc2, A and B (fc1 is kept)."""

    fc2_hz: tuple[float, ...]
    A: tuple[float, ...]
    B: tuple[float, ...]

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "FilterGrid":
        """{fc2_hz: {min, max, step}, A: [...], B: [...]}."""
        try:
            fc2 = cfg["fc2_hz"]
            lo, hi, step = float(fc2["min"]), float(fc2["max"]), float(fc2["step"])
            a_values, b_values = tuple(map(float, cfg["A"])), tuple(map(float, cfg["B"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise UserError(f"filter tuning grid: needs fc2_hz {{min, max, step}}, A [..], B [..] ({exc})") from None
        if not (0 < lo <= hi and step > 0) or not a_values or not b_values:
            raise UserError(f"filter tuning grid: need 0 < fc2 min <= max, step > 0 and non-empty A, B; got {dict(cfg)}")
        n = int(np.floor((hi - lo) / step + 1e-9)) + 1
        return cls(tuple(round(lo + k * step, 12) for k in range(n)), a_values, b_values)

    def candidates(self, fc1: float) -> list[FilterParams]:
        return [FilterParams(fc1, fc2, a, b) for fc2, a, b in itertools.product(self.fc2_hz, self.A, self.B)]


def command_wave(onsets: Sequence[tuple[np.ndarray, float]], t: np.ndarray) -> np.ndarray:
    """+-1 square wave switched at burst onsets: (onset times, gain) per summed neuron; 0 before the first."""
    times = np.concatenate([np.asarray(o, dtype=np.float64) for o, _ in onsets] or [np.empty(0)])
    signs = np.concatenate([np.full(np.size(o), np.sign(g)) for o, g in onsets] or [np.empty(0)])
    order = np.argsort(times, kind="stable")
    times, signs = times[order], signs[order]
    latest = np.searchsorted(times, t + 1e-12, side="right") - 1
    return np.where(latest >= 0, signs[np.maximum(latest, 0)], 0.0)


@dataclass(frozen=True)
class JointFit:
    """One filter on one joint: its lag behind the command wave and its servo-tick ripple."""

    params: FilterParams
    lag_deg: float  # angle's fundamental behind the command wave's, 0..360
    extra_reversals_per_period: float
    ripple_deg: float

    def to_dict(self) -> dict[str, float]:
        p = self.params
        return {"fc1": p.fc1, "fc2": p.fc2, "A": p.A, "B": p.B, "lag_deg": self.lag_deg,
                "extra_reversals_per_period": self.extra_reversals_per_period, "ripple_deg": self.ripple_deg}


@dataclass(frozen=True)
class Window:
    """Where a joint is measured: scale from step `scale_from`, measure steps [start, stop) (whole periods)."""

    scale_from: int
    start: int
    stop: int
    h: float
    frequency_hz: float
    servo_stride: int


def fit(signal: np.ndarray, wave: np.ndarray, joint: Joint, params: FilterParams, w: Window) -> JointFit:
    """Filter and scale `signal` as `joint` would with `params`; measure lag and ripple in the window."""
    return _fit(signal, _wave_phase_deg(wave, w), joint, params, w)


def _wave_phase_deg(wave: np.ndarray, w: Window) -> float:
    segment = wave[w.start:w.stop]
    return fundamental_phase_deg(segment, np.arange(segment.size) * w.h, w.frequency_hz)


def _fit(signal: np.ndarray, wave_phase_deg: float, joint: Joint, params: FilterParams, w: Window) -> JointFit:
    y = lowpass(signal, w.h, params)
    angle = scale(y, joint.min_angle, joint.max_angle, reference=y[w.scale_from:])[w.start:w.stop]
    t = np.arange(angle.size) * w.h
    lag = (fundamental_phase_deg(angle, t, w.frequency_hz) - wave_phase_deg) % 360.0
    r = ripple(angle[::w.servo_stride], w.servo_stride * w.h, 1.0 / w.frequency_hz)
    return JointFit(params, float(lag), r.extra_reversals_per_period, r.amplitude_deg)


def lag_error_deg(lag: float, target: float) -> float:
    return abs((lag - target + 180.0) % 360.0 - 180.0)


def tune(signal: np.ndarray, wave: np.ndarray, joint: Joint, grid: FilterGrid, target_lag_deg: float,
         w: Window) -> JointFit:
    """The candidate (joint's fc1, grid's fc2/A/B) closest to the target lag among the ripple-free ones.

    If no candidate is ripple-free, the fewest extra reversals win, then the lag. Ties go
    to the earlier candidate in grid order, so the choice is deterministic.
    """
    best, best_key = None, None
    wave_phase = _wave_phase_deg(wave, w)  # the same for every candidate
    for params in grid.candidates(joint.filter.fc1):
        f = _fit(signal, wave_phase, joint, params, w)
        key = (f.extra_reversals_per_period, lag_error_deg(f.lag_deg, target_lag_deg))
        if best_key is None or key < best_key:
            best, best_key = f, key
    return best


def command_waves(run, names: Sequence[str], joints: Sequence[Joint], period_s: float) -> dict[str, np.ndarray]:
    """Each joint's command wave from the burst onsets (`cpg.analysis.bursts.burst_onsets`) of its summed neurons."""

    steps, neurons = run.result.spikes()
    h = run.t[1] - run.t[0]
    index = {n: i for i, n in enumerate(names)}
    return {j.name: command_wave([(burst_onsets(steps[neurons == index[n]] * h, period_s), g) for n, g in j.terms],
                                 run.t) for j in joints}


def design_filters(run, names: Sequence[str], joints: Sequence[Joint], reference_of: Mapping[str, str],
                   reference_filter: Mapping[str, FilterParams], grid: FilterGrid, w: Window) -> dict[str, Any]:
    """Tune every joint in `reference_of` to the lag its reference joint has with `reference_filter`.

    `reference_of` maps joint -> reference joint (e.g. knee -> hip of the same leg, hip ->
    itself); `reference_filter` gives the reference joints' filters. Returns per joint the
    target lag, the fit of the joint's current filter and the tuned fit.
    """
    by_name = {j.name: j for j in joints}
    unknown = sorted(set(reference_of) - set(by_name) | set(reference_of.values()) - set(by_name))
    if unknown:
        raise UserError(f"filter design: unknown joint(s) {', '.join(unknown)}")
    waves = command_waves(run, names, joints, 1.0 / w.frequency_hz)
    targets = {ref: fit(run.signals[ref], waves[ref], by_name[ref], reference_filter[ref], w).lag_deg
               for ref in set(reference_of.values())}
    out = {}
    for name, ref in reference_of.items():
        joint = by_name[name]
        current = fit(run.signals[name], waves[name], joint, joint.filter, w)
        tuned = tune(run.signals[name], waves[name], joint, grid, targets[ref], w)
        out[name] = {"reference_joint": ref, "target_lag_deg": targets[ref], "current": current, "tuned": tuned,
                     "command_wave_phase_deg": fundamental_phase_deg(
                         waves[name][w.start:w.stop], np.arange(w.stop - w.start) * w.h, w.frequency_hz)}
    return out
