"""How close a firmware run is to the float64 reference: spikes, angles, walking frequency."""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np


@dataclass(frozen=True)
class Agreement:
    reference_spikes: int
    test_spikes: int
    exact: float  # fraction of reference spikes matched at the same update
    within_1: float  # ... within +-1 update
    within_2: float
    first_divergence_step: int | None  # first update whose spikes differ (None: identical)
    max_angle_error_deg: float
    rms_angle_error_deg: float
    frequency_hz: float  # reference walking frequency (mean over joints)
    frequency_error: float  # largest relative difference over joints

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@nb.njit(cache=True)
def _matched(ref: np.ndarray, test: np.ndarray, tol: int) -> int:  # pragma: no cover - compiled
    """Reference spike times (sorted) that have a test spike within tol updates (one-to-one, greedy).

    Each reference spike, in order, takes the nearest unused test spike in reach (the earlier
    one on a tie).
    """
    used = np.zeros(test.size, dtype=np.bool_)
    hits = 0
    lo = 0
    for t in ref:
        while lo < test.size and test[lo] < t - tol:
            lo += 1
        best, best_d = -1, tol + 1
        k = lo
        while k < test.size and test[k] <= t + tol:
            d = abs(test[k] - t)
            if not used[k] and d < best_d:
                best, best_d = k, d
            k += 1
        if best >= 0:
            used[best] = True
            hits += 1
    return hits


def spike_agreement(ref_raster: np.ndarray, test_raster: np.ndarray) -> tuple[float, float, float, int | None]:
    """Fractions of reference spikes matched exactly / within 1 / within 2 updates, first differing update."""
    n_ref = int(ref_raster.sum())
    if np.array_equal(ref_raster, test_raster):
        return 1.0, 1.0, 1.0, None
    counts = []
    for tol in (0, 1, 2):
        hits = sum(_matched(np.flatnonzero(ref_raster[:, i]), np.flatnonzero(test_raster[:, i]), np.int64(tol))
                   for i in range(ref_raster.shape[1]))
        counts.append(hits / n_ref if n_ref else 1.0)
    diff = np.flatnonzero((ref_raster != test_raster).any(axis=1))
    return counts[0], counts[1], counts[2], (int(diff[0]) if diff.size else None)


def walking_frequency(angle: np.ndarray, tick_s: float, settle_s: float = 2.0) -> float:
    """Frequency (Hz) of a joint trajectory from its upward mean crossings (linearly interpolated)."""
    k0 = int(round(settle_s / tick_s))
    x = np.asarray(angle[k0:], dtype=np.float64)
    x = x - x.mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if up.size < 2:
        return float("nan")
    t = (up + (-x[up]) / (x[up + 1] - x[up])) * tick_s
    return float((up.size - 1) / (t[-1] - t[0]))


def agreement(ref_raster, ref_commands, test_raster, test_commands, tick_s: float) -> Agreement:
    exact, w1, w2, first = spike_agreement(ref_raster, test_raster)
    err = np.asarray(test_commands, dtype=np.float64) - np.asarray(ref_commands, dtype=np.float64)
    f_ref = np.array([walking_frequency(ref_commands[:, j], tick_s) for j in range(ref_commands.shape[1])])
    f_test = np.array([walking_frequency(test_commands[:, j], tick_s) for j in range(ref_commands.shape[1])])
    rel = np.abs(f_test - f_ref) / f_ref
    return Agreement(int(ref_raster.sum()), int(test_raster.sum()), exact, w1, w2, first,
                     float(np.abs(err).max()), float(np.sqrt(np.mean(err**2))), float(np.nanmean(f_ref)),
                     float(np.nanmax(rel)) if np.isfinite(rel).any() else float("nan"))
