import math
from pathlib import Path

import numpy as np
import pytest

from cpg.model.readout import joint_mapping_from_dict
from cpg.readout.angles import joint_signals, run_angles
from cpg.errors import UserError
from cpg.analysis.bursts import burst_onsets
from cpg.analysis.gait import gait_checks
from cpg.model.topologies import read_thesis_tables, thesis_1p5hz

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "thesis"
NETWORKS = thesis_1p5hz(*read_thesis_tables(DATA / "table08_canonical_1p5hz.csv", DATA / "table09_network2_1p5hz.csv"))
SETTLE_S = 2.0


def test_joint_mapping_round_trips_and_rejects_bad_fields():
    mapping = NETWORKS["double_bump"].joints
    assert joint_mapping_from_dict(mapping.to_dict()) == mapping
    bad = mapping.to_dict()
    bad["joints"][1]["range_deg"] = [180, 120]
    with pytest.raises(UserError, match="left_knee.*range_deg"):
        joint_mapping_from_dict(bad)
    bad = mapping.to_dict()
    bad["joints"][0]["filter"] = {"fc1": 15}
    with pytest.raises(UserError, match="left_hip.*filter"):
        joint_mapping_from_dict(bad)


def test_joint_signal_is_the_signed_weighted_sum():
    raster = np.array([[1, 0, 1], [0, 1, 1], [0, 0, 0]], dtype=np.uint8)
    mapping = joint_mapping_from_dict({"joints": [
        {"name": "knee", "terms": {"a": 1, "b": 1, "c": -2}, "range_deg": [120, 180], "filter": {"fc1": 15, "fc2": 2}}]})
    np.testing.assert_array_equal(joint_signals(raster, ["a", "b", "c"], mapping)["knee"], [-1, -1, 0])
    with pytest.raises(UserError, match="'c' is not in"):
        joint_signals(raster[:, :2], ["a", "b"], mapping)


def test_gait_checks_on_a_known_sinusoid():
    f = 1.25
    t = np.arange(0, 4 / f, 0.002)
    hip = 12.5 + 22.5 * np.sin(2 * np.pi * f * t)
    knee = 150 + 30 * np.sin(2 * np.pi * f * t - np.pi / 2)  # lags the hip by 90 deg
    c = gait_checks(t, hip, knee, f)
    assert c.knee_lag_deg == pytest.approx(90.0, abs=0.5)
    assert (c.hip_min_deg, c.hip_max_deg) == (pytest.approx(-10, abs=0.01), pytest.approx(35, abs=0.01))
    assert (c.knee_min_deg, c.knee_max_deg) == (pytest.approx(120, abs=0.01), pytest.approx(180, abs=0.01))
    assert c.knee_flexion_peaks_per_period == pytest.approx(1.0)


def steady_checks(name):
    top = NETWORKS[name]
    run = run_angles(top.network, top.joints, 6.0, scale_from_s=SETTLE_S)
    steps, neurons = run.result.spikes()
    cpg1 = burst_onsets(steps[neurons == 0] * top.network.h, 1 / 1.5)
    period = float(np.median(np.diff(cpg1[cpg1 > SETTLE_S])))
    k0 = int(round(cpg1[cpg1 > SETTLE_S][0] / top.network.h))
    k1 = k0 + int(round(5 * period / top.network.h))
    t = run.t[k0:k1] - run.t[k0]
    a = {k: v[k0:k1] for k, v in run.angles.items()}
    onsets = np.round(cpg1[cpg1 > SETTLE_S] / top.network.h).astype(int)
    strides = list(zip(onsets[:-1], onsets[1:]))  # whole steady-state periods, onset to onset
    checks = {leg: gait_checks(t, a[f"{leg}_hip"], a[f"{leg}_knee"], 1 / period) for leg in ("left", "right")}
    return run, checks, strides


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_thesis_gait_claims_hold_at_1p5_hz(name):
    run, checks, strides = steady_checks(name)
    # scale() only puts the single most extreme sample after SETTLE_S on each end of the range;
    # a steady gait must reach both ends in every stride (no amplitude drift or beating).
    assert len(strides) >= 4, strides
    for joint, lo, hi in (("hip", -10, 35), ("knee", 120, 180)):
        for leg in ("left", "right"):
            angle = run.angles[f"{leg}_{joint}"]
            for s0, s1 in strides:
                assert angle[s0:s1].min() == pytest.approx(lo, abs=0.5), (leg, joint, s0 * run.t[1])
                assert angle[s0:s1].max() == pytest.approx(hi, abs=0.5), (leg, joint, s0 * run.t[1])
    for leg, c in checks.items():
        assert c.knee_at_midstance_deg > 165, (leg, c)  # stance knee nearly straight
        assert c.knee_at_midswing_deg < 140, (leg, c)  # swing knee bent
        expected_peaks = 2 if "double_bump" in name else 1
        assert c.knee_flexion_peaks_per_period == pytest.approx(expected_peaks, abs=0.01), (leg, c)


#: One 20 ms servo tick at 1.5 Hz, in degrees of the cycle: the resolution of every commanded angle.
TICK_DEG = 360 * 0.02 * 1.5


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(
    strict=True, reason="known miss: Double Bump's knee lags its hip by 76 deg at the angle level (two "
    "extensors shift the knee's fundamental), 1.3 ticks short of 90")) if n == "double_bump" else n
    for n in sorted(NETWORKS)])
def test_knee_lags_hip_by_90_deg_to_a_servo_tick(name):
    """The thesis: "knee lags hip by about 90 deg"; a command cannot place it finer than one tick (10.8 deg)."""
    _, checks, _ = steady_checks(name)
    for leg, c in checks.items():
        assert abs(c.knee_lag_deg - 90) <= TICK_DEG, (leg, c.knee_lag_deg)


def test_double_bump_2_gives_the_same_angles_as_double_bump():
    """The thesis: network 2 makes the same 90 deg shift with small weights, "same angles as the originals".

    The hips are driven by the same oscillator neurons in both, so they agree exactly; the knees'
    delay is made differently, so they agree to the controller's resolution: the same range, the
    same two flexion peaks, and the same lag to within one servo tick."""
    run1, checks1, _ = steady_checks("double_bump")
    run2, checks2, _ = steady_checks("double_bump2")
    window = run1.t >= SETTLE_S
    for joint in ("left_hip", "right_hip"):
        np.testing.assert_array_equal(run1.angles[joint][window], run2.angles[joint][window])
    for leg in ("left", "right"):
        c1, c2 = checks1[leg], checks2[leg]
        assert abs(c1.knee_lag_deg - c2.knee_lag_deg) <= TICK_DEG, (leg, c1.knee_lag_deg, c2.knee_lag_deg)
        assert c1.knee_flexion_peaks_per_period == pytest.approx(2) and c2.knee_flexion_peaks_per_period == pytest.approx(2)
        assert abs(c1.knee_min_deg - c2.knee_min_deg) < 0.5 and abs(c1.knee_max_deg - c2.knee_max_deg) < 0.5


def test_summed_signals_equals_a_plain_loop_bit_for_bit():
    """The compiled summer adds gain * spike term by term from 0.0, as a plain loop does (signed zeros included)."""
    from cpg.readout.angles import summed_signals

    rng = np.random.default_rng(7)
    raster = (rng.random((5, 40, 4)) < 0.3).astype(np.uint8)
    gains = rng.normal(size=(5, 4)) * 10.0 ** rng.integers(-3, 9, size=(5, 4))
    gains[0, 1] = -0.0
    got = summed_signals(raster[:, :, :], gains)
    for p in range(5):
        for s in range(40):
            want = 0.0
            for k in range(4):
                want = want + float(gains[p, k]) * float(raster[p, s, k])
            assert got[p, s] == want and math.copysign(1.0, got[p, s]) == math.copysign(1.0, want)
    with pytest.raises(UserError, match="gains"):
        summed_signals(raster, gains[:, :3])
