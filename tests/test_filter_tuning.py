"""The per-joint filter design: command waves, lag measurement, the ripple-first choice,
and the Canonical application with the thesis' own 1.5 Hz stage-1/2 rows."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.model.readout import Joint
from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.protocols.filter_tuning import FilterGrid, Window, command_wave, design_filters, fit, tune
from cpg.protocols.canonical import analyse, canonical_application

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "thesis"
H = 0.002
F = 1.0
HIP = Joint("hip", (("X", 1.0),), -10.0, 35.0, FilterParams(15.0, 1.0))


def window(n_periods_settle=2, n_periods=4, f=F):
    per = int(round(1 / f / H))
    return Window(n_periods_settle * per, n_periods_settle * per, (n_periods_settle + n_periods) * per, H, f, 10)


def square(f=F, periods=7):
    t = np.arange(int(round(periods / f / H))) * H
    return t, np.where((t * f) % 1.0 < 0.5, 1.0, -1.0)


def test_command_wave_switches_at_onsets_by_the_gain_sign():
    t = np.arange(0, 3.0, 0.5)
    wave = command_wave([(np.array([0.5, 2.0]), 1.0), (np.array([1.0, 2.5]), -2.0)], t)
    np.testing.assert_array_equal(wave, [0, 1, -1, -1, 1, -1])


def test_lag_of_a_linear_filter_is_the_two_rc_phase_shifts():
    # a square wave is non-zero at every sample, so lasttime stays 0 and A, B do nothing:
    # the output's fundamental lags by atan(f/fc1) + atan(f/fc2) (continuous-time RC)
    _, sig = square()
    for fc2 in (0.5, 1.0, 4.0):
        lag = fit(sig, sig, HIP, FilterParams(15.0, fc2, A=160.0, B=8.0), window()).lag_deg
        expected = math.degrees(math.atan(F / 15.0) + math.atan(F / fc2))
        assert lag == pytest.approx(expected, abs=1.0)


def test_tune_picks_the_candidate_nearest_the_target_lag():
    _, sig = square()
    target = math.degrees(math.atan(F / 15.0) + math.atan(F / 2.0))
    grid = FilterGrid((0.5, 1.0, 2.0, 4.0), (0.0,), (0.0,))
    assert tune(sig, sig, HIP, grid, target, window()).params.fc2 == 2.0


def test_tune_prefers_a_ripple_free_filter_to_a_closer_lag():
    # bursts of spikes 40 ms apart: a 10 Hz second stage lets every spike through as a bump
    t, wave = square()
    sig = np.where(np.round(t / H).astype(int) % 20 == 0, wave, 0.0)
    w = window()
    rippled = fit(sig, wave, HIP, FilterParams(15.0, 10.0), w)
    assert rippled.extra_reversals_per_period > 0
    grid = FilterGrid((0.5, 1.0, 10.0), (0.0, 160.0), (0.0,))
    fits = {p: fit(sig, wave, HIP, p, w) for p in grid.candidates(15.0)}
    smooth = [p for p, f in fits.items() if f.extra_reversals_per_period == 0]
    assert smooth and all(p.fc2 < 10.0 for p in smooth)  # every 10 Hz candidate ripples
    best = tune(sig, wave, HIP, grid, rippled.lag_deg, w)
    assert best.params in smooth
    assert best.lag_deg == min((fits[p].lag_deg for p in smooth), key=lambda lag: abs(lag - rippled.lag_deg))


def test_grid_from_config_and_bad_grid():
    grid = FilterGrid.from_config({"fc2_hz": {"min": 0.25, "max": 1.0, "step": 0.25}, "A": [0, 160], "B": [0]})
    assert grid.fc2_hz == (0.25, 0.5, 0.75, 1.0)
    assert len(grid.candidates(15.0)) == 8
    with pytest.raises(UserError, match="fc2"):
        FilterGrid.from_config({"fc2_hz": {"min": 2.0, "max": 1.0, "step": 0.25}, "A": [0], "B": [0]})
    with pytest.raises(UserError, match="grid"):
        FilterGrid.from_config({"A": [0], "B": [0]})


def test_tuned_knee_keeps_the_spike_level_delay_on_the_thesis_1p5hz_rows():
    """Thesis tables 12/13 at 1.5 Hz: one knee spike per burst, so the summed knee signal's
    fundamental barely lags the hip's; the tuned filter must carry the knee neurons' ~90 deg
    onset delay to the angle without ripple, and give a straight stance / bent swing knee."""
    s1 = pd.read_csv(DATA / "table12_stage1_frequency.csv")
    s2 = pd.read_csv(DATA / "table13_stage2_phase.csv")
    row1 = s1[np.isclose(s1["frequency_hz"], 1.5)].iloc[0].to_dict()
    row2 = s2[np.isclose(s2["frequency_hz"], 1.5) & np.isclose(s2["phase_deg"], 90)].iloc[0].to_dict()
    hip, knee = FilterParams(15.0, 5.0, 160.0, 0.0), FilterParams(15.0, 5.0, 160.0, 0.0)  # table15, 1.5 Hz
    top = canonical_application(row1, row2, 1.5, hip, knee)
    run, res = analyse(top, 1.5, 2, 4)
    k0, k1 = res["window_steps"]
    w = Window(int(round(2 / 1.5 / H)), k0, k1, H, res["frequency_hz"], 10)
    grid = FilterGrid.from_config({"fc2_hz": {"min": 0.25, "max": 8.0, "step": 0.25}, "A": [40, 160, 320], "B": [0, 15]})
    design = design_filters(run, top.network.names, top.joints.joints, {"left_hip": "left_hip", "left_knee": "left_hip"},
                            {"left_hip": hip}, grid, w)
    tuned = design["left_knee"]["tuned"]
    assert tuned.extra_reversals_per_period == 0
    assert abs(tuned.lag_deg - design["left_knee"]["target_lag_deg"]) < 3.0
    _, res_tuned = analyse(top.with_joint_filters({"left_knee": tuned.params}), 1.5, 2, 4, result=run.result)
    checks = res_tuned["checks"]["left"]
    onset = res["phases"]["LKE"]["measured_deg"]
    assert abs(checks.knee_lag_deg - onset) < 5.0
    assert checks.knee_at_midstance_deg > 165 and checks.knee_at_midswing_deg < 140
