import numpy as np
import pytest
from scipy.signal import lfilter

from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.readout.filter import lowpass, power_spectrum, ripple, scale, suggest_fc1

H = 0.002


def rc_coefficient(fc, h):
    return h / (1.0 / (2 * np.pi * fc) + h)


def test_without_adaptation_it_is_two_cascaded_rc_lowpasses():
    rng = np.random.default_rng(5)
    spikes = (rng.random(3000) < 0.2).astype(float) - (rng.random(3000) < 0.1)
    a1, a2 = rc_coefficient(15.0, H), rc_coefficient(1.0, H)
    expected = lfilter([a2], [1, -(1 - a2)], lfilter([a1], [1, -(1 - a1)], spikes))
    np.testing.assert_allclose(lowpass(spikes, H, FilterParams(15.0, 1.0)), expected, rtol=1e-12, atol=1e-15)


def test_constant_input_settles_to_the_input_value():
    # DC gain of each first-order stage is 1; with B the first spike interval scales the input
    out = lowpass(np.full(5000, 0.7), H, FilterParams(15.0, 2.0, A=140.0, B=15.0))
    assert out[-1] == pytest.approx(0.7, rel=1e-9)


def test_b_scales_spikes_by_the_last_interval():
    # a spike every 10 steps: lasttime = 9 h after the first interval, input gain 1 + B*9h
    train = np.zeros(20000)
    train[::10] = 1.0
    b = 15.0
    out = lowpass(train, H, FilterParams(15.0, 0.2, A=0.0, B=b))
    assert out[-2000:].mean() == pytest.approx(0.1 * (1 + b * 9 * H), rel=2e-3)


def test_a_slows_the_first_stage_after_sparse_spikes():
    train = np.zeros(400)
    train[[0, 100]] = 1.0  # the second spike ends a 0.198 s interval
    fast = lowpass(train, H, FilterParams(15.0, 1000.0))
    slow = lowpass(train, H, FilterParams(15.0, 1000.0, A=140.0))
    # after the second spike the adaptive first stage decays more slowly
    assert slow[150] > fast[150] > 0


def test_scaling_maps_the_extremes_onto_the_range():
    y = np.array([-0.2, -0.05, 0.0, 0.3, 0.9, 0.1])
    out = scale(y, -10.0, 35.0)
    assert out.min() == pytest.approx(-10.0) and out.max() == pytest.approx(35.0)
    assert out[2] == pytest.approx(12.5)  # zero maps to the middle of the range
    assert out[1] == pytest.approx(12.5 - 22.5 * 0.25)  # negative side scaled by |min|


def test_scaling_reference_window_sets_the_scale():
    y = np.array([5.0, -1.0, 1.0])
    out = scale(y, 0.0, 10.0, reference=y[1:])
    assert out[1:].tolist() == pytest.approx([0.0, 10.0])
    assert out[0] == pytest.approx(5.0 + 5.0 * 5.0)


def test_bad_input_is_a_user_error():
    with pytest.raises(UserError, match="fc2"):
        FilterParams(15.0, 0.0)
    with pytest.raises(UserError, match="NaN"):
        lowpass(np.array([0.0, np.nan]), H, FilterParams(15.0, 1.0))
    with pytest.raises(UserError, match="max_angle"):
        scale(np.ones(3), 10.0, 5.0)


def test_power_spectrum_finds_a_sine_and_parseval_holds():
    t = np.arange(4096) * H
    x = np.sin(2 * np.pi * 7.5 * t)
    f, p = power_spectrum(x, H)
    assert f[np.argmax(p)] == pytest.approx(7.5, abs=f[1])
    # total power ~ variance (Hann window: ~ within a few percent)
    assert np.sum(p) * f[1] == pytest.approx(np.var(x), rel=0.05)


def test_suggest_fc1_passes_a_square_waves_first_harmonics():
    # a 1.5 Hz square wave: 95 % of its power is below the 7th harmonic (10.5 Hz)
    t = np.arange(8000) * H
    x = np.sign(np.sin(2 * np.pi * 1.5 * t))
    fc1 = suggest_fc1(x, H, fraction=0.95)
    assert 7.5 <= fc1 <= 13.5


def test_ripple_counts_spurious_reversals():
    t = np.arange(0, 2.0, 0.02)
    clean = np.sin(2 * np.pi * t)
    assert ripple(clean, 0.02, 1.0).extra_reversals_per_period == 0
    wobbly = clean + 0.3 * np.sin(2 * np.pi * 6 * t)
    r = ripple(wobbly, 0.02, 1.0)
    assert r.extra_reversals_per_period > 0 and r.amplitude_deg > 0.05
