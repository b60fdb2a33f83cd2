"""Differential tests: the numba kernel against the plain-Python reference (cpg.sim.reference)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.sim.kernel import Watch, simulate_population
from cpg.sim.reference import run as oracle_run

DATA = Path(__file__).resolve().parents[1] / "data" / "thesis"
FIELDS = ("vthresh", "a", "b", "ginc", "d", "tau")


def _table_rows() -> np.ndarray:
    """Neuron parameter rows of tables 12-14 and 16's magnitudes: the space the GA explores."""
    rows = []
    for name in ("table12_stage1_frequency.csv", "table13_stage2_phase.csv", "table14_stage2_phase_I23x1000.csv"):
        rows.append(pd.read_csv(DATA / name)[list(FIELDS)].to_numpy(float))
    return np.vstack(rows)


ROWS = _table_rows()


def random_network(rng: np.random.Generator):
    """2-12 neurons, random inhibitory links, parameters over the thesis' magnitudes (to ~1e9)."""
    n = int(rng.integers(2, 13))
    neurons = []
    for _ in range(n):
        base = ROWS[rng.integers(len(ROWS))] * rng.uniform(0.2, 5.0, size=6)
        p = {f: float(x) for f, x in zip(FIELDS, base)}
        p["tau"] = abs(p["tau"]) * (1 if rng.random() < 0.9 else -1)
        p["c"] = 0.0 if rng.random() < 0.7 else float(rng.uniform(-1.0, 0.5)) * p["vthresh"]
        p["t_reset"] = None if rng.random() < 0.3 else float(11 / (24 * rng.uniform(0.5, 3.5)))
        neurons.append(p)
    links = []
    for i in range(n):
        for j in range(n):
            if i != j and rng.random() < 0.4:
                links.append((i, j, -float(10 ** rng.uniform(2, 9))))
    return neurons, links


def as_arrays(neurons, links):
    n = len(neurons)
    params = np.zeros((1, n, 8))
    for i, p in enumerate(neurons):
        t_reset = math.inf if p["t_reset"] is None else p["t_reset"]
        params[0, i] = [p["vthresh"], p["a"], p["b"], p["ginc"], p["d"], p["tau"], p["c"], t_reset]
    weights = np.zeros((1, n, n))
    for s, t, w in links:
        weights[0, s, t] += w
    return params, weights


N_NETWORKS = 200
N_STEPS = 400


@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_kernel_matches_oracle_on_random_networks(order, integrator):
    rng = np.random.default_rng(20061)
    total_spikes = 0
    spiking_networks = 0
    diverged_networks = 0
    for k in range(N_NETWORKS):
        neurons, links = random_network(rng)
        params, weights = as_arrays(neurons, links)
        res = simulate_population(params, weights, N_STEPS, order=order, integrator=integrator, traces=True)
        spikes, v_trace, g_trace = oracle_run(neurons, links, N_STEPS, order=order, integrator=integrator)
        v_ref, g_ref = np.array(v_trace), np.array(g_trace)
        blown = np.flatnonzero(~(np.isfinite(v_ref) & np.isfinite(g_ref)).all(axis=1))
        upto = blown[0] if len(blown) else N_STEPS
        # the kernel stops a member at the step its state stops being finite, and says so
        assert res.diverged[0, 0] == (blown[0] if len(blown) else -1), f"network {k}: divergence not reported"
        spikes = [s for s in spikes if s[0] < upto]
        kernel_spikes = sorted((s, i) for s, i in zip(*res.spikes(0)) if s < upto)
        assert kernel_spikes == sorted(spikes), f"network {k}: rasters differ"
        assert np.array_equal(res.v[0, :upto], v_ref[:upto]), f"network {k}: v differs"
        assert np.array_equal(res.g[0, :upto], g_ref[:upto]), f"network {k}: g differs"
        diverged_networks += bool(len(blown))
        total_spikes += len(spikes)
        spiking_networks += bool(spikes)
    # the comparison must be about networks that do something
    assert spiking_networks >= 0.8 * N_NETWORKS
    assert total_spikes > 50 * N_NETWORKS
    assert diverged_networks < 0.2 * N_NETWORKS


def test_population_members_are_independent_and_match_oracle():
    """A batched call equals separate oracle runs, with shared (invariant) neurons in play."""
    rng = np.random.default_rng(7)
    neurons, links = random_network(rng)
    while len(neurons) < 4:
        neurons, links = random_network(rng)
    params, weights = as_arrays(neurons, links)
    P = 13  # not a multiple of the kernel's block size
    params = np.repeat(params, P, axis=0)
    weights = np.repeat(weights, P, axis=0)
    # vary only the last neuron; make sure it has no outgoing links so the others are shared
    last = len(neurons) - 1
    weights[:, last, :] = 0.0
    params[1:, last, 1] *= rng.uniform(0.2, 5.0, size=P - 1)
    shared = simulate_population(params, weights, 300, traces=True)
    unshared = simulate_population(params, weights, 300, traces=True, share_invariant=False)
    assert np.array_equal(shared.raster, unshared.raster)
    assert np.array_equal(shared.v, unshared.v) and np.array_equal(shared.g, unshared.g)
    for p in range(P):
        nrns = [dict(x) for x in neurons]
        nrns[last]["a"] = params[p, last, 1]
        lks = [(s, t, w) for (s, t, w) in links if s != last]
        spikes, _, _ = oracle_run(nrns, lks, 300)
        assert sorted(zip(*shared.spikes(p))) == sorted(spikes)


def _oracle_watch(spikes, sequence, captures, stop_q):
    """The state machine of `Watch`, replayed on an oracle spike list."""
    q, seq_steps, cap_steps = 0, [-1] * len(sequence), [-1] * len(captures)
    last_step = None
    for step, i in spikes:
        if last_step is not None and step != last_step:
            if q >= len(sequence) or (captures and all(c >= 0 for c in cap_steps) and q >= stop_q):
                return seq_steps, cap_steps, last_step + 1
        last_step = step
        for c, (nrn, lo, hi) in enumerate(captures):
            if cap_steps[c] < 0 and nrn == i and lo <= q <= hi:
                cap_steps[c] = step
        if q < len(sequence) and sequence[q] == i:
            seq_steps[q] = step
            q += 1
    if last_step is not None and (q >= len(sequence) or (captures and all(c >= 0 for c in cap_steps) and q >= stop_q)):
        return seq_steps, cap_steps, last_step + 1
    return seq_steps, cap_steps, None


def test_watch_records_and_stops_like_a_replay_of_the_spikes():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(60):
        neurons, links = random_network(rng)
        n = len(neurons)
        sequence = tuple(int(x) for x in rng.integers(0, n, size=3))
        captures = ((int(rng.integers(0, n)), 1, 2),)
        stop_q = 2
        params, weights = as_arrays(neurons, links)
        res = simulate_population(params, weights, N_STEPS, watch=Watch(sequence, captures, stop_q))
        if res.diverged[0, 0] >= 0:
            continue
        spikes, _, _ = oracle_run(neurons, links, N_STEPS)
        seq_steps, cap_steps, stop = _oracle_watch(spikes, sequence, captures, stop_q)
        assert list(res.sequence_steps[0]) == seq_steps
        assert list(res.capture_steps[0]) == cap_steps
        assert res.steps_run[0] == (N_STEPS if stop is None else stop)
        kept = [s for s in spikes if s[0] < res.steps_run[0]]
        assert sorted(zip(*res.spikes(0))) == sorted(kept)
        checked += stop is not None
    assert checked >= 10  # the early exit was exercised
