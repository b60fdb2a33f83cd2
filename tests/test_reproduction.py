"""Reproduction checks against mathematics and the thesis' published numbers (fast)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.model.network import Network, Neuron, load_network
from cpg.sim.kernel import rk4_solve, simulate
from cpg.search.objectives import STAGE1_GENES, STAGE2_GENES, oscillations, phases

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data" / "thesis"
H = 0.002
EPS = np.finfo(float).eps


# ---- RK4 on dx/dt = x ----------------------------------------------------------------
#
# One RK4 step multiplies x by R(h) = 1 + h + h^2/2 + h^3/6 + h^4/24, the exact flow by
# e^h, and e^h - R(h) = h^5/120 + h^6/720 + ... lies between h^5/120 and h^5/120 * e^h.
# After N = 1/h steps, e - R^N = (e^h - R) * sum_k e^(kh) R^(N-1-k), and every term of
# the sum lies between R^(N-1) and e^(1-h), so
#     N h^5/120 * R(h)^(N-1)  <=  e - R^N  <=  N h^5/120 * e,   i.e. about h^4 e / 120.
# At h = 0.002 both ends are 3.62e-13. Rounding adds about an ulp of x per step with
# random sign: ~sqrt(N) eps e = 1.3e-14 in all; we allow four times that (a worst-case
# N * ulp bound, 1.2e-12, would swamp the truncation error and make the lower bound
# useless). A third-order scheme would be off by ~h^3 e / 24 = 9e-10, a fifth-order one
# by ~1e-15: both fail.

N_STEPS = 500
R = 1 + H + H**2 / 2 + H**3 / 6 + H**4 / 24
TRUNCATION_LOW = N_STEPS * H**5 / 120 * R ** (N_STEPS - 1)
TRUNCATION_HIGH = N_STEPS * H**5 / 120 * math.e
ROUNDING = 4 * math.sqrt(N_STEPS) * EPS * math.e


def test_rk4_solver_error_on_exponential_growth_is_fourth_order():
    t, x = rk4_solve(lambda t, x: x, 1.0, 1.0, H)
    assert t[-1] == pytest.approx(1.0) and len(t) == N_STEPS + 1
    error = math.e - x[-1]
    assert TRUNCATION_LOW - ROUNDING < error < TRUNCATION_HIGH + ROUNDING
    assert TRUNCATION_LOW == pytest.approx(3.62e-13, rel=0.01) and ROUNDING < 0.2 * TRUNCATION_LOW


def test_kernel_integrates_with_the_same_rk4():
    """dv/dt = a - b v with a = 1, b = -1 (g = 0, threshold out of reach): v + 1 = e^t."""
    cell = Neuron("x", vthresh=1e9, a=1.0, b=-1.0, ginc=0.0, d=0.0, tau=1.0)
    res = simulate(Network((cell,), h=H), n_steps=N_STEPS, traces=True)
    error = math.e - (res.v[0, -1, 0] + 1.0)  # the state after update 499 is at t = 500 h = 1 s
    assert TRUNCATION_LOW - ROUNDING < error < TRUNCATION_HIGH + ROUNDING


# ---- table04: the half-centre oscillator ---------------------------------------------


def half_centre(t_reset, **kw) -> Network:
    """table04's network (the example file) with the given IFA2 reset time (None = plain IFA)."""
    net = load_network(ROOT / "examples" / "half_centre.yaml")
    t4 = pd.read_csv(DATA / "table04_ifa2_test.csv").iloc[1]
    assert net.neurons[0].a == t4.a and net.neurons[0].d == t4.d and net.weights()[0, 1] == t4.I12
    return replace(net, neurons=tuple(replace(n, t_reset=t_reset) for n in net.neurons), **kw)


def cycle_periods(net: Network, duration: float) -> np.ndarray:
    """Periods (s) between successive CPG1 burst onsets (a CPG1 spike after a CPG2 spike, or the first)."""
    steps, neurons = simulate(net, duration).spikes(0)
    onsets, previous = [], None
    for k, i in zip(steps, neurons):
        if i == 0 and previous != 0:
            onsets.append(k)
        previous = i
    return np.diff(onsets) * net.h


#: table04's reported behaviour: IFA2 holds "just below 0.5 Hz"; plain IFA starts "just below 0.5 Hz" and
#: rises to a steady 0.63 Hz at about 7.6 s. "Just below 0.5" is read as 0.45 - 0.5 Hz (a tenth below 0.5
#: would have been printed as 0.45); 0.63 as printed, to +-0.005.
JUST_BELOW_HALF_HZ = (0.45, 0.5)
IFA_STEADY_HZ = (0.625, 0.635)


@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_ifa2_half_centre_is_periodic_from_its_first_cycle(integrator):
    periods = cycle_periods(half_centre(0.3, integrator=integrator), 10.0)
    assert len(periods) >= 4
    assert np.all(np.abs(np.diff(periods)) / periods[:-1] < 0.01)  # from the first cycle on


@pytest.mark.xfail(strict=True, reason="known miss (docs/simulator.md): the model's IFA2 half-centre runs at "
                   "0.519 Hz (split) / 0.520 Hz (joint), 4 % above the thesis' 'just below 0.5 Hz'")
@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_ifa2_half_centre_runs_just_below_half_a_hertz(integrator):
    frequency = 1 / cycle_periods(half_centre(0.3, integrator=integrator), 10.0).mean()
    assert JUST_BELOW_HALF_HZ[0] <= frequency < JUST_BELOW_HALF_HZ[1]


@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_plain_ifa_half_centre_drifts_up_to_a_steady_frequency(integrator):
    periods = cycle_periods(half_centre(None, integrator=integrator), 10.0)
    frequency = 1 / periods
    # the drift and its direction: up, monotonically over the first cycles, then steady within 1 %
    assert np.all(np.diff(frequency[:3]) > 0)
    assert abs(frequency[-1] - frequency[-2]) / frequency[-1] < 0.01
    # the thesis' ratio of steady IFA to IFA2 is 0.63 / (0.45 .. 0.5) = 1.26 .. 1.4: a common time-scale
    # error of the model (its IFA2 runs 4 % fast) cancels in it
    ifa2 = 1 / cycle_periods(half_centre(0.3, integrator=integrator), 10.0).mean()
    ratio = frequency[-1] / ifa2
    assert IFA_STEADY_HZ[0] / JUST_BELOW_HALF_HZ[1] <= ratio <= IFA_STEADY_HZ[1] / JUST_BELOW_HALF_HZ[0]
    # both start from rest, so IFA's first (slowest) cycle is IFA2's: "starts just below 0.5 Hz" too
    assert frequency[0] == frequency.min() and frequency[0] == pytest.approx(ifa2, rel=0.02)


@pytest.mark.xfail(strict=True, reason="known miss (docs/simulator.md): plain IFA starts at 0.509 Hz and settles "
                   "at 0.660 Hz (split; 0.661 joint) by about 3.8 s, against the thesis' just below 0.5 Hz, "
                   "0.63 Hz and about 7.6 s")
@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_plain_ifa_half_centre_matches_table04_numbers(integrator):
    periods = cycle_periods(half_centre(None, integrator=integrator), 10.0)
    frequency = 1 / periods
    assert JUST_BELOW_HALF_HZ[0] <= frequency[0] < JUST_BELOW_HALF_HZ[1]
    assert IFA_STEADY_HZ[0] <= frequency[-1] <= IFA_STEADY_HZ[1]


def test_jacobi_update_locks_identical_neurons_in_step():
    """Why the update order matters.

    With a simultaneous (Jacobi) update both neurons see the same previous-step signals;
    two identical neurons then have identical states after every step, fire together
    and inhibit each other together, forever: no half-centre. Gauss-Seidel lets CPG1's
    spike reach CPG2 within the same step, which breaks the symmetry.
    """
    jacobi = simulate(half_centre(0.3, order="jacobi"), 10.0)
    assert jacobi.raster[0, :, 0].sum() > 10
    np.testing.assert_array_equal(jacobi.raster[0, :, 0], jacobi.raster[0, :, 1])
    seidel = simulate(half_centre(0.3), 10.0)
    assert not (seidel.raster[0, :, 0] & seidel.raster[0, :, 1]).any()  # they never fire together
    assert seidel.raster[0, :, 1].sum() > 10


# ---- table12: stage-1 replay ------------------------------------------------------------

TABLE12 = pd.read_csv(DATA / "table12_stage1_frequency.csv")


@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_table12_rows_from_1p5_to_3p5_hz_meet_the_stage1_criterion(integrator):
    rows = TABLE12[TABLE12.frequency_hz >= 1.5]
    assert len(rows) == 9
    genes = rows[list(STAGE1_GENES)].to_numpy(float)
    for f, chromosome in zip(rows.frequency_hz, genes):
        scores = oscillations(chromosome, f, integrator=integrator)
        assert scores.fitness[0] < 9e-6, f"{f} Hz: fitness {scores.fitness[0]:.3g} s^2"
        assert scores.measured_frequency_hz[0] == pytest.approx(f, rel=0.02)


def test_table12_slow_rows_miss_their_frequency_as_printed():
    """docs/model.md#stage-1-oscillations: two decimals are too coarse for 0.5 and 0.75 Hz; replaying them misses the target."""
    for f in (0.5, 0.75):
        chromosome = TABLE12[TABLE12.frequency_hz == f][list(STAGE1_GENES)].to_numpy(float)[0]
        scores = oscillations(chromosome, f)
        assert scores.fitness[0] > 9e-6
        assert abs(scores.measured_frequency_hz[0] - f) / f > 0.1


def test_population_replay_equals_row_by_row_replay():
    """All table12 rows at one target in one population call: members do not interact."""
    genes = TABLE12[list(STAGE1_GENES)].to_numpy(float)
    together = oscillations(genes, 2.0)
    alone = [oscillations(g, 2.0).fitness[0] for g in genes]
    np.testing.assert_array_equal(together.fitness, alone)
    assert together.fitness[TABLE12.frequency_hz == 2.0][0] < 9e-6


# ---- tables 13 and 14: stage-2 replay ------------------------------------------------------
#
# Each row's CPG3 with table12's oscillator of its frequency must start its burst at the row's
# published phase after CPG1. Both starts are whole steps, and two-decimal genes can move a spike by
# a step: the tolerance is two steps, 2 * 360 h f degrees (1.4 deg at 1 Hz, 5 deg at 3.5 Hz).

TABLE13 = pd.read_csv(DATA / "table13_stage2_phase.csv")
TABLE14 = pd.read_csv(DATA / "table14_stage2_phase_I23x1000.csv")
#: (table, frequency, phase) -> measured phase: the rows the model does not reproduce (docs/simulator.md:
#: table12's 0.5 / 0.75 Hz oscillators run at 0.42 / 0.89 Hz as printed; table14's 45 deg rows miss
#: by 3-24 deg, within two steps only at 3.25 and 3.5 Hz)
STAGE2_MISSES = {
    (13, 0.5, 45): 41.4, (13, 0.5, 90): 88.56, (13, 0.75, 45): 43.74, (13, 2.25, 90): 76.14, (13, 2.5, 90): 84.6,
    (13, 3.5, 90): 98.28,
    (14, 0.5, 45): 36.0, (14, 0.75, 45): 68.58, (14, 1.0, 45): 59.04, (14, 1.25, 45): 54.9, (14, 1.5, 45): 52.92,
    (14, 1.75, 45): 68.04, (14, 2.0, 45): 50.4, (14, 2.25, 45): 51.84, (14, 2.5, 45): 50.4, (14, 2.75, 45): 55.44,
    (14, 3.0, 45): 49.68, (14, 3.5, 90): 45.36,
}
STAGE2_ROWS = [(n, float(r.frequency_hz), float(r.phase_deg)) for n, t in ((13, TABLE13), (14, TABLE14))
               for r in t.itertuples()]


def _stage2_case(n, f, p):
    miss = (n, f, p) in STAGE2_MISSES
    marks = [pytest.mark.xfail(strict=True, reason=f"known miss: measured {STAGE2_MISSES[(n, f, p)]} deg")] if miss else []
    return pytest.param(n, f, p, marks=marks, id=f"table{n}-{f:g}Hz-{p:g}deg")


@pytest.mark.parametrize("table,f,published_deg", [_stage2_case(*r) for r in STAGE2_ROWS])
def test_stage2_rows_replay_at_their_published_phase(table, f, published_deg):
    rows = TABLE13 if table == 13 else TABLE14
    row = rows[np.isclose(rows.frequency_hz, f) & np.isclose(rows.phase_deg, published_deg)]
    oscillator = TABLE12[np.isclose(TABLE12.frequency_hz, f)][list(STAGE1_GENES)].to_numpy(float)[0]
    scores = phases(row[list(STAGE2_GENES)].to_numpy(float), oscillator, f, published_deg,
                    i23_scale=1.0 if table == 13 else 1000.0)
    assert abs(scores.measured_phase_deg[0] - published_deg) <= 2 * 360 * H * f + 1e-9  # + rounding of 360 f dt
