"""Phase relations of the walking networks, measured on simulated spikes.

Tolerances: exact relations (flexor/extensor and left/right antiphase, hip neurons
following their oscillator) hold to within 2 steps = 4 ms = 2.2 deg at 1.5 Hz plus the
burst-onset jitter of one step; we allow 5 deg. The 90 deg knee delay is a recovery
time from a huge inhibition, not a designed constant: the thesis itself only says
"about 90 deg", and one 20 ms servo tick is 10.8 deg at 1.5 Hz, so we allow +/-15 deg.
"""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.readout.angles import joint_signals
from cpg.sim.kernel import simulate
from cpg.analysis.bursts import burst_onsets, onset_lag_deg
from cpg.model.builders import half_centre
from cpg.model.network import Network
from cpg.model.topologies import read_thesis_tables, thesis_1p5hz

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "thesis"
TABLES = read_thesis_tables(DATA / "table08_canonical_1p5hz.csv", DATA / "table09_network2_1p5hz.csv")
NETWORKS = thesis_1p5hz(*TABLES)
SETTLE_S = 1.5
DURATION_S = 5.0


def circular_error(measured, expected):
    return abs((measured - expected + 180.0) % 360.0 - 180.0)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name, top in NETWORKS.items():
        r = simulate(top.network, DURATION_S)
        steps, neurons = r.spikes()
        times = {n: steps[neurons == i] * top.network.h for i, n in enumerate(top.network.names)}
        cpg1 = burst_onsets(times["CPG1"], 1 / 1.5)
        period = float(np.median(np.diff(cpg1[cpg1 > SETTLE_S])))
        out[name] = (top, times, period, r)
    return out


def _table07_half_centre(**changes):
    """table07's 1.5 Hz half-centre on its own (the oscillators of table08 / table09), with printed values changed."""
    row = pd.read_csv(DATA / "table07_hco_1p5hz.csv").iloc[0]
    params = {k: float(row[k]) for k in ("vthresh", "c", "b", "a", "ginc", "d", "tau")}
    params["t_reset"] = float(row["t_reset_s"])
    params.update(changes)
    neurons, links = half_centre(params, float(row["I12"]), float(row["I21"]))
    return Network(tuple(neurons), tuple(links))


def _period(net):
    steps, neurons = simulate(net, DURATION_S).spikes()
    t = steps[neurons == 0] * net.h
    onsets = t[np.r_[True, np.diff(t) > 0.1]]  # a plain gap rule, not cpg.analysis.bursts
    return float(np.median(np.diff(onsets[onsets > SETTLE_S])))


def test_every_network_runs_the_table07_half_centre_unchanged(runs):
    """Nothing feeds back into CPG1-CPG2, so their spikes are those of the half-centre alone, step for step."""
    alone = simulate(_table07_half_centre(), DURATION_S).raster[0]
    for name, (top, _, period, r) in runs.items():
        np.testing.assert_array_equal(r.raster[0][:, :2], alone, err_msg=name)
        assert period == pytest.approx(_period(_table07_half_centre()), abs=1e-12), name


def test_table07_half_centre_misses_1p5_hz_by_less_than_its_printing():
    """table07 prints a and d as whole numbers; half a unit of either moves the period far more than
    the 1.5 Hz miss (0.686 s for 0.667 s), so the miss is within what the printed table can say and no
    tighter frequency check against the thesis is possible (the period itself: the kernel's oracle tests)."""
    period = _period(_table07_half_centre())
    miss = abs(period - 1 / 1.5)
    for field, half_unit in (("a", 0.5), ("d", 0.5)):
        row = pd.read_csv(DATA / "table07_hco_1p5hz.csv").iloc[0]
        moved = [abs(_period(_table07_half_centre(**{field: float(row[field]) + s * half_unit})) - period)
                 for s in (-1, 1)]
        assert max(moved) > miss, (field, moved, miss)


@pytest.mark.parametrize("name", sorted(NETWORKS))
def test_motor_neurons_burst_at_their_designed_phase(runs, name):
    top, times, period, _ = runs[name]
    for neuron, (leader, expected) in top.expected_phase.items():
        lag = onset_lag_deg(burst_onsets(times[neuron], period), burst_onsets(times[leader], period), period, SETTLE_S)
        tol = 5.0 if expected == 0 else 15.0
        assert circular_error(lag, expected) <= tol, (neuron, leader, lag)


@pytest.mark.parametrize("name", ["canonical", "canonical2", "double_bump", "double_bump2"])
def test_left_right_and_flexor_extensor_antiphase(runs, name):
    _, times, period, _ = runs[name]
    on = {n: burst_onsets(t, period) for n, t in times.items()}
    # right pair entrained in antiphase to the left pair; oscillators of a pair in antiphase
    assert circular_error(onset_lag_deg(on["CPG2"], on["CPG1"], period, SETTLE_S), 180) <= 5
    assert circular_error(onset_lag_deg(on["CPG4"], on["CPG1"], period, SETTLE_S), 0) <= 5
    assert circular_error(onset_lag_deg(on["CPG3"], on["CPG1"], period, SETTLE_S), 180) <= 5


def test_hip_signals_of_the_two_legs_are_opposite(runs):
    # Canonical: left hip flexor bursts with the right hip extensor, so the hip drives mirror
    top, _, _, r = runs["canonical"]
    sig = joint_signals(r.raster[0], top.network.names, top.joints)
    k0 = int(SETTLE_S / top.network.h)
    left, right = sig["left_hip"][k0:], sig["right_hip"][k0:]
    # spike-for-spike up to a step of timing: compare 20 ms bins
    def bins(x):
        return x[: x.size // 10 * 10].reshape(-1, 10).sum(1)

    assert np.corrcoef(bins(left), bins(right))[0, 1] < -0.9


def test_double_bump_has_two_extensors_and_one_flexor_per_knee():
    top = NETWORKS["double_bump"]
    for joint in ("left_knee", "right_knee"):
        gains = dict(top.joints.joint(joint).terms)
        assert sorted(np.sign(list(gains.values()))) == [-1, 1, 1]


def test_canonical_has_twelve_neurons_and_double_bump_ten_reduced_four():
    assert NETWORKS["canonical"].network.n == 12
    assert NETWORKS["double_bump"].network.n == 10
    assert NETWORKS["reduced_canonical"].network.n == 4


def test_reduced_network_gives_the_same_left_knee_as_canonical2(runs):
    # by symmetry the four-neuron form should reproduce the full network's spikes for one leg
    full_top, full_t, _, _ = runs["canonical2"]
    red_top, red_t, _, _ = runs["reduced_canonical"]
    np.testing.assert_array_equal(full_t["LKE"], red_t["K1"])
    np.testing.assert_array_equal(full_t["LKF"], red_t["K2"])
