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
from cpg.search.objectives import STAGE1_GENES, oscillations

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


@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_ifa2_half_centre_is_periodic_from_its_first_cycle_near_half_a_hertz(integrator):
    periods = cycle_periods(half_centre(0.3, integrator=integrator), 10.0)
    assert len(periods) >= 4
    assert np.all(np.abs(np.diff(periods)) / periods[:-1] < 0.01)  # from the first cycle on
    frequency = 1 / periods.mean()
    assert frequency == pytest.approx(0.5, rel=0.10)  # thesis: "just below 0.5 Hz"; we get 0.519 (split)


@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_plain_ifa_half_centre_drifts_up_to_a_steady_frequency(integrator):
    periods = cycle_periods(half_centre(None, integrator=integrator), 10.0)
    frequency = 1 / periods
    # starts near 0.5 Hz, ends faster: the drift and its direction
    assert frequency[0] == pytest.approx(0.5, rel=0.05)
    assert frequency[-1] > 1.2 * frequency[0]
    assert np.all(np.diff(frequency[:3]) > 0)
    # steady at the end: the last cycles agree within 1 %, near the thesis' 0.63 Hz (we get 0.66)
    assert abs(frequency[-1] - frequency[-2]) / frequency[-1] < 0.01
    assert frequency[-1] == pytest.approx(0.63, rel=0.06)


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
    """SPEC 6: two decimals are too coarse for 0.5 and 0.75 Hz; replaying them misses the target."""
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
