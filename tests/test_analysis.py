"""cpg.analysis: the one burst-onset definition, lags and burst shape on hand-built spike trains."""

import numpy as np
import pytest

from cpg.analysis import burst_onset_steps, burst_onsets, burst_shape, onset_lag_deg
from cpg.errors import UserError


def periodic_bursts(period_s, first_s, spikes, spacing_s, n_bursts):
    """Spike times of `n_bursts` bursts, `spikes` each `spacing_s` apart, one per period from `first_s`."""
    return np.array([first_s + k * period_s + j * spacing_s for k in range(n_bursts) for j in range(spikes)])


def test_onsets_are_the_first_spike_of_each_burst():
    t = periodic_bursts(1.0, 0.1, spikes=5, spacing_s=0.05, n_bursts=4)
    np.testing.assert_allclose(burst_onsets(t, 1.0), [0.1, 1.1, 2.1, 3.1])


def test_a_gap_of_exactly_a_quarter_period_starts_a_burst_and_a_shorter_one_does_not():
    assert burst_onsets([0.0, 0.25, 0.49], 1.0).tolist() == [0.0, 0.25]
    assert burst_onsets([], 1.0).size == 0


@pytest.mark.parametrize("frequency_hz", [1.1, 1.5, 2.0, 3.0])
def test_step_onsets_need_at_least_a_quarter_period_of_silent_steps(frequency_hz):
    """An onset follows ceil(T/4 / h) or more steps without a spike (an integer oracle)."""
    h, period = 0.002, 1.0 / frequency_hz
    need = int(np.ceil(0.25 * period / h))
    rng = np.random.default_rng(3)  # gaps inside bursts (1..5 steps) and around the threshold (need +- 3)
    gaps = np.where(np.arange(300) % 5 == 0, rng.integers(need - 3, need + 4, 300), rng.integers(1, 6, 300))
    steps = np.cumsum(gaps)
    expected = steps[np.r_[True, np.diff(steps) >= need]]
    assert 10 < expected.size < 60  # some threshold gaps count, some do not
    np.testing.assert_array_equal(burst_onset_steps(steps, h, period), expected)
    if frequency_hz == 1.5:  # the human controller's frequency: the same as its old rule, > round(T/4 / h) steps
        np.testing.assert_array_equal(expected, steps[np.r_[True, np.diff(steps) > int(round(0.25 * period / h))]])


def test_onset_lag_is_the_delay_after_the_leaders_latest_onset():
    leader = np.arange(5) * 1.0
    follower = leader + 0.25
    assert onset_lag_deg(follower, leader, 1.0) == pytest.approx(90.0)
    assert onset_lag_deg(follower, leader, 1.0, after_s=2.0) == pytest.approx(90.0)
    with pytest.raises(UserError):
        onset_lag_deg([0.5], [1.0], 1.0)


def test_burst_shape_counts_spikes_and_measures_length():
    t = periodic_bursts(1.0, 0.0, spikes=6, spacing_s=0.04, n_bursts=5)
    shape = burst_shape(t, 1.0)
    assert shape["spikes_per_burst"] == 6
    assert shape["length_periods"] == pytest.approx(0.2)
    assert np.isnan(burst_shape([0.0, 0.01], 1.0)["spikes_per_burst"])
