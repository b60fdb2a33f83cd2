"""Bursts in spike trains: onsets, lags between neurons, burst shape.

One burst-onset definition for every stage: a spike is a burst onset when the neuron was
silent for at least `min_gap_fraction` of a period before it (the first spike always
is). A quarter period is longer than any gap inside a burst (the thesis' bursts end in
sparse tail spikes ~0.14 T apart) and shorter than the ~T/2 silence between bursts.

`alternation_onsets` is the half-centre stage's variant for runs whose period is not
known in advance (start-up transients, IFA vs IFA2): an onset is a spike of one
neuron of the pair after the other's spike.
"""

from __future__ import annotations

import numpy as np

from cpg.errors import UserError

#: Silence before a burst onset, as a fraction of the period.
MIN_GAP_FRACTION = 0.25


def burst_onset_mask(spike_times_s, period_s: float, min_gap_fraction: float = MIN_GAP_FRACTION) -> np.ndarray:
    """True for the spikes (sorted times) that start a burst: after >= min_gap_fraction * period of silence."""
    t = np.asarray(spike_times_s, dtype=np.float64)
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    return np.r_[True, np.diff(t) >= min_gap_fraction * period_s]


def burst_onsets(spike_times_s, period_s: float, min_gap_fraction: float = MIN_GAP_FRACTION) -> np.ndarray:
    """Times of the spikes that follow a silence of at least `min_gap_fraction` of a period."""
    t = np.asarray(spike_times_s, dtype=np.float64)
    return t[burst_onset_mask(t, period_s, min_gap_fraction)]


def burst_onset_steps(spike_steps, h: float, period_s: float, min_gap_fraction: float = MIN_GAP_FRACTION) -> np.ndarray:
    """`burst_onsets` of spikes given as update indices (step h); returns the onsets' indices."""
    steps = np.asarray(spike_steps, dtype=np.int64)
    return steps[burst_onset_mask(steps * h, period_s, min_gap_fraction)]


def onset_lag_deg(follower_s, leader_s, period_s: float, after_s: float = 0.0) -> float:
    """Median lag (deg, 0..360) of each follower burst onset after the leader's latest onset."""
    f = np.asarray(follower_s)
    f = f[f >= after_s]
    lead = np.asarray(leader_s)
    lags = []
    for t in f:
        prior = lead[lead <= t + 1e-12]
        if prior.size:
            lags.append(((t - prior[-1]) / period_s * 360.0) % 360.0)
    if not lags:
        raise UserError("onset_lag_deg: no follower burst after a leader burst")
    return float(np.median(lags))


def burst_shape(spike_times_s, period_s: float) -> dict[str, float]:
    """Mean burst length (fraction of a period, first to last spike) and spikes per burst."""
    t = np.asarray(spike_times_s, dtype=np.float64)
    onsets = burst_onsets(t, period_s)
    if onsets.size < 2:
        return {"length_periods": float("nan"), "spikes_per_burst": float("nan")}
    lengths, counts = [], []
    for start, stop in zip(onsets[:-1], onsets[1:]):
        burst = t[(t >= start) & (t < stop)]
        lengths.append((burst[-1] - burst[0]) / period_s)
        counts.append(burst.size)
    return {"length_periods": float(np.mean(lengths)), "spikes_per_burst": float(np.mean(counts))}


def alternation_onsets(raster: np.ndarray, neuron: int) -> np.ndarray:
    """Steps where `neuron` of a two-neuron raster spikes and the pair's previous spike (in update order) was the other's."""
    steps, who = np.nonzero(raster)
    previous = np.concatenate([[-1], who[:-1]])
    return steps[(who == neuron) & (previous != neuron)]
