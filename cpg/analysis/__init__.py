"""Measurements on runs: burst onsets and lags, gait checks, coupling ranges (no simulation here)."""

from cpg.analysis.bursts import (
    MIN_GAP_FRACTION, alternation_onsets, burst_onset_mask, burst_onset_steps, burst_onsets, burst_shape, onset_lag_deg,
)
from cpg.analysis.coupling import coupling_ranges
from cpg.analysis.gait import GaitChecks, count_minima, fundamental_phase_deg, gait_checks

__all__ = [
    "MIN_GAP_FRACTION", "alternation_onsets", "burst_onset_mask", "burst_onset_steps", "burst_onsets", "burst_shape",
    "onset_lag_deg", "coupling_ranges", "GaitChecks", "count_minima", "fundamental_phase_deg", "gait_checks",
]
