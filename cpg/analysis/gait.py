"""Gait checks: the numbers behind the thesis' claims about a leg's hip and knee trajectories."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def fundamental_phase_deg(x: np.ndarray, t: np.ndarray, frequency_hz: float) -> float:
    """Phase (deg) of the `frequency_hz` component of x(t): x ~ cos(2 pi f t - phase)."""
    w = 2.0 * np.pi * frequency_hz
    c = np.sum((x - x.mean()) * np.cos(w * t))
    s = np.sum((x - x.mean()) * np.sin(w * t))
    return float(np.degrees(np.arctan2(s, c)))


def count_minima(x: np.ndarray, prominence: float) -> int:
    """Local minima at least `prominence` deep of a trace spanning whole periods.

    The trace is treated as periodic (padded with copies of itself) so a minimum at the
    window's edge is counted once.
    """
    from scipy.signal import find_peaks  # here, not at the top: scipy.signal costs ~1 s to import in every job

    x = np.asarray(x)
    n = x.size
    peaks, _ = find_peaks(-np.concatenate([x, x, x]), prominence=prominence)
    return int(np.count_nonzero((peaks >= n) & (peaks < 2 * n)))


@dataclass(frozen=True)
class GaitChecks:
    """Numbers behind the thesis' claims about a leg's hip and knee trajectories."""

    hip_min_deg: float
    hip_max_deg: float
    knee_min_deg: float
    knee_max_deg: float
    knee_lag_deg: float  # knee angle's fundamental behind the hip's, 0..360
    knee_at_midstance_deg: float  # mean knee angle where the hip passes 0 deg moving back
    knee_at_midswing_deg: float  # ... moving forward
    knee_flexion_peaks_per_period: float  # local knee-angle minima (prominence >= 5 % of range)


def gait_checks(t: np.ndarray, hip: np.ndarray, knee: np.ndarray, frequency_hz: float) -> GaitChecks:
    """Measure one leg over a window of whole periods (t from the window's start)."""
    t = np.asarray(t)
    hip, knee = np.asarray(hip), np.asarray(knee)
    n_periods = (t[-1] - t[0] + (t[1] - t[0])) * frequency_hz
    lag = (fundamental_phase_deg(knee, t, frequency_hz) - fundamental_phase_deg(hip, t, frequency_hz)) % 360.0
    cross = np.flatnonzero(np.sign(hip[1:]) != np.sign(hip[:-1]))
    backward = [k for k in cross if hip[k + 1] < hip[k]]
    forward = [k for k in cross if hip[k + 1] > hip[k]]
    nan = float("nan")
    span = float(knee.max() - knee.min())
    return GaitChecks(
        hip_min_deg=float(hip.min()), hip_max_deg=float(hip.max()),
        knee_min_deg=float(knee.min()), knee_max_deg=float(knee.max()),
        knee_lag_deg=float(lag),
        knee_at_midstance_deg=float(np.mean(knee[backward])) if backward else nan,
        knee_at_midswing_deg=float(np.mean(knee[forward])) if forward else nan,
        knee_flexion_peaks_per_period=count_minima(knee, 0.05 * span) / n_periods if span > 0 else 0.0,
    )


def cycle_extremum(cycle, column: str, fn, lo: float, hi: float) -> tuple[float, float]:
    """(value, phase %) of the min (fn = np.argmin) or max (np.argmax) of a gait-cycle column within phase [lo, hi)."""
    y = cycle.angles[column]
    sel = np.flatnonzero((cycle.phase >= lo) & (cycle.phase < hi))
    k = sel[fn(y[sel])]
    return float(y[k]), float(100 * cycle.phase[k])


@dataclass(frozen=True)
class KneeBumps:
    """The human knee's double bump over one cycle: (angle deg, phase %) of each feature (knee = 180 - flexion)."""

    stance_bump: tuple[float, float]  # flexion peak (angle minimum) in phase 0 .. 30 %
    mid_stance: tuple[float, float]  # extension peak (maximum) in 30 .. 60 %
    swing_bump: tuple[float, float]  # flexion peak (minimum) in 60 .. 90 %

    @property
    def double_bump(self) -> bool:
        """Stance flexion more than 5 deg below mid-stance, and the swing flexion deeper than the stance one."""
        return self.stance_bump[0] < self.mid_stance[0] - 5 and self.swing_bump[0] < self.stance_bump[0]


def knee_bumps(cycle, leg: str) -> KneeBumps:
    """The double-bump features of `leg`'s knee in a gait cycle (thesis 8.1, Figure 12)."""
    col = f"{leg}_knee_deg"
    return KneeBumps(cycle_extremum(cycle, col, np.argmin, 0.0, 0.3), cycle_extremum(cycle, col, np.argmax, 0.3, 0.6),
                     cycle_extremum(cycle, col, np.argmin, 0.6, 0.9))
