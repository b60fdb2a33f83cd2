"""Spike sums -> smooth joint angles: the thesis' two-stage low-pass and its scaling.

Filter (thesis Figure 29; its layout was lost in extraction, docs/model.md#the-filter states
the reconstruction used here). Per sample k of step h:

    if signal[k] != 0:  lasttime = tspike; tspike = 0     (a spike of the input)
    else:               tspike += h
    RC1 = (1 + A*lasttime) / (2 pi fc1);  alpha1 = h / (RC1 + h)
    RC2 = 1 / (2 pi fc2);                 alpha2 = h / (RC2 + h)
    x = alpha1 * signal[k] * (1 + B*lasttime) + (1 - alpha1) * x
    y = alpha2 * x + (1 - alpha2) * y

One sample of the filter is `cpg.sim.equations.filter_step` (the model's one copy, which the
numba controller backend and the range analysis call too); this module runs it over whole signals.

Choices where the figure is illegible (documented in docs/networks.md, tested):
- a "spike of the input" is any non-zero sample of the summed signal, whatever its
  sign or size, and the interval bookkeeping happens *before* the sample is filtered,
  so the sample that ends an interval already sees the new `lasttime`;
- x, y, lasttime and tspike all start at 0.
With A = B = 0 this is exactly two cascaded first-order RC low-passes.

Scaling (docs/model.md#scaling) is asymmetric: positive and negative half-waves are scaled by
their own extreme so both ends of the joint range are reached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.sim.equations import TWO_PI, constant_alpha, filter_step


@nb.njit(cache=True, error_model="numpy")
def _filter_members(signal, h, fc1, fc2, A, B):  # pragma: no cover - compiled
    P, S = signal.shape
    out = np.empty((P, S))
    for p in range(P):
        alpha2 = constant_alpha(h, fc2[p], 1.0, TWO_PI)
        x = 0.0
        y = 0.0
        lasttime = 0.0
        tspike = 0.0
        for k in range(S):
            x, y, lasttime, tspike = filter_step(signal[p, k], h, fc1[p], A[p], B[p], alpha2, x, y, lasttime, tspike,
                                                 0.0, 1.0, TWO_PI)
            out[p, k] = y
    return out


def lowpass_members(signal: np.ndarray, h: float, fc1, fc2, A=0.0, B=0.0) -> np.ndarray:
    """The filter for P signals (P, S) at once, each with its own fc1, fc2, A, B; returns y (P, S).

    The human fitness filters a whole population with this; `lowpass` is its one-signal case.
    """
    signal = np.ascontiguousarray(signal, dtype=np.float64)
    if signal.ndim != 2:
        raise UserError(f"filter: the signals must be 2-D (members, samples), got shape {signal.shape}")
    if not np.all(np.isfinite(signal)):
        raise UserError("filter: the signal contains NaN or infinite samples")
    if not (h > 0 and math.isfinite(h)):
        raise UserError(f"filter: h must be > 0 s, got {h!r}")
    P = signal.shape[0]
    cols = [np.ascontiguousarray(np.broadcast_to(np.asarray(c, dtype=np.float64), (P,))) for c in (fc1, fc2, A, B)]
    return _filter_members(signal, float(h), *cols)


def lowpass(signal: np.ndarray, h: float, params: FilterParams) -> np.ndarray:
    """Filter a summed spike signal sampled every `h` s; returns y (same length)."""
    signal = np.asarray(signal, dtype=np.float64)
    if signal.ndim != 1:
        raise UserError(f"filter: the signal must be 1-D, got shape {signal.shape}")
    return lowpass_members(signal[None], h, params.fc1, params.fc2, params.A, params.B)[0]


def scale(y: np.ndarray, min_angle: float, max_angle: float, reference: np.ndarray | None = None) -> np.ndarray:
    """Asymmetric scaling into [min_angle, max_angle] (degrees), calibrated on `reference` (default `y`).

    `cpg.readout.scaling.calibrate` then `apply_scale`: positive samples are divided by
    max(reference), negative ones by |min(reference)|. A half-wave that never occurs leaves
    its end of the range unreached: the mid-range is the zero of the filtered signal.
    """
    from cpg.readout.scaling import apply_scale, calibrate

    if not max_angle > min_angle:
        raise UserError(f"scaling: max_angle ({max_angle!r}) must be greater than min_angle ({min_angle!r})")
    y = np.asarray(y, dtype=np.float64)
    ref = y if reference is None else np.asarray(reference, dtype=np.float64)
    if ref.size == 0:
        raise UserError("scaling: empty signal")
    positive, negative = calibrate(ref)
    return apply_scale(y, min_angle, max_angle, positive, negative)


def power_spectrum(signal: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided periodogram (frequencies in Hz, power per Hz) of a mean-removed, Hann-windowed signal."""
    from scipy.signal import periodogram

    signal = np.asarray(signal, dtype=np.float64)
    n = signal.size
    if n < 4:
        raise UserError(f"power spectrum: need at least 4 samples, got {n}")
    return periodogram(signal, fs=1.0 / h, window="hann", detrend="constant", scaling="density")


def suggest_fc1(signal: np.ndarray, h: float, fraction: float = 0.95, band_max_hz: float = 50.0) -> float:
    """fc1 (Hz): the frequency below which `fraction` of the power in [0, band_max_hz] lies.

    The band excludes the intra-burst spike rate (~100 Hz for the thesis' oscillators),
    which is what the first stage must remove; what remains is the burst envelope and
    its harmonics, the gait content fc1 must pass (the thesis read ~15 Hz off Figure 31).
    """
    if not 0 < fraction < 1:
        raise UserError(f"suggest_fc1: fraction must be in (0, 1), got {fraction!r}")
    freqs, power = power_spectrum(signal, h)
    band = freqs <= band_max_hz
    cumulative = np.cumsum(power[band])
    if cumulative[-1] <= 0:
        raise UserError("suggest_fc1: the signal has no power below band_max_hz (is it constant?)")
    k = int(np.searchsorted(cumulative, fraction * cumulative[-1]))
    return float(freqs[band][k])


@dataclass(frozen=True)
class Ripple:
    """How far a joint trajectory is from one rise and one fall per period."""

    reversals_per_period: float  # direction changes per period (2 = clean)
    extra_reversals_per_period: float  # reversals beyond the two turning points
    amplitude_deg: float  # largest movement between spurious reversals (0 = none)


def ripple(angle: np.ndarray, sample_s: float, period_s: float, tol_deg: float = 1e-9) -> Ripple:
    """Measure ripple on a trajectory sampled every `sample_s` s (e.g. the 20 ms servo tick).

    The window should span whole periods: it is treated as periodic (its last run joins
    its first when both go the same way). It is split into monotone runs (steps smaller
    than `tol_deg` are ignored); the two largest runs of each period are its main rise
    and fall, every other run is ripple, a servo reversing for a tick or two.
    """
    angle = np.asarray(angle, dtype=np.float64)
    steps = np.diff(angle)
    steps = steps[np.abs(steps) > tol_deg]
    if steps.size == 0:
        return Ripple(0.0, 0.0, 0.0)
    signs = np.sign(steps)
    boundaries = np.flatnonzero(signs[1:] != signs[:-1]) + 1
    runs = [chunk.sum() for chunk in np.split(steps, boundaries)]
    if len(runs) > 1 and np.sign(runs[0]) == np.sign(runs[-1]):
        runs = [runs[0] + runs[-1]] + runs[1:-1]
    runs = np.array(runs)
    n_periods = angle.size * sample_s / period_s
    reversals = len(runs) if len(runs) > 1 else 0
    main = 2 * max(1, int(round(n_periods)))
    spurious = np.sort(np.abs(runs))[:-main] if len(runs) > main else np.array([])
    extra = max(0, len(runs) - main)
    return Ripple(
        reversals_per_period=reversals / n_periods,
        extra_reversals_per_period=extra / n_periods,
        amplitude_deg=float(spurious.max()) if spurious.size else 0.0,
    )
