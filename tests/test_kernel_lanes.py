"""The kernel's wide, vectorised lane path against the oracle, bit for bit.

`test_kernel_vs_oracle.py` checks single networks (one lane); here whole populations
run as SIMD lanes (more than `MIN_VECTOR_LANES` per worker), with lane refill, shared
neurons and the watch's early exit, and every member must equal its own oracle run.
"""

from __future__ import annotations

import numpy as np
import pytest

import cpg.sim.kernel
from cpg.sim.kernel import MIN_VECTOR_LANES, Watch, simulate_population
from cpg.sim.reference import run as oracle_run
from test_kernel_vs_oracle import as_arrays, random_network

N_STEPS = 250
FIELDS = ("vthresh", "a", "b", "ginc", "d", "tau", "c", "t_reset")


def member_network(params: np.ndarray, weights: np.ndarray):
    """One member's arrays back into the oracle's (neurons, links) form."""
    neurons = []
    for row in params:
        p = dict(zip(FIELDS, map(float, row)))
        p["t_reset"] = None if np.isinf(p["t_reset"]) else p["t_reset"]
        neurons.append(p)
    n = len(neurons)
    links = [(j, i, float(weights[j, i])) for j in range(n) for i in range(n) if weights[j, i] != 0]
    return neurons, links


def population(seed: int, members: int, vary: slice):
    """A random topology; members differ by U(0.5, 2) factors on the neurons in `vary`."""
    rng = np.random.default_rng(seed)
    neurons, links = random_network(rng)
    while len(neurons) < 3 or not links:
        neurons, links = random_network(rng)
    params, weights = as_arrays(neurons, links)
    params = np.repeat(params, members, axis=0)
    weights = np.repeat(weights, members, axis=0)
    n = params.shape[1]
    idx = np.arange(n)[vary]
    params[1:, idx, :6] *= rng.uniform(0.5, 2.0, size=(members - 1, len(idx), 6))
    return params, weights


@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_wide_population_equals_the_oracle_member_by_member(order, integrator, monkeypatch):
    params, weights = population(31 + len(order) + len(integrator), 80, slice(None))
    monkeypatch.setattr(cpg.sim.kernel, "MAX_LANES", 32)  # 80 members on <= 32 lanes: lanes are refilled
    width, _ = cpg.sim.kernel._schedule(80)
    assert MIN_VECTOR_LANES <= width <= 32
    res = simulate_population(params, weights, N_STEPS, order=order, integrator=integrator, traces=True)
    full_runs = spikes_compared = 0
    for p in range(0, 80, 3):
        neurons, links = member_network(params[p], weights[p])
        spikes, v_ref, g_ref = oracle_run(neurons, links, N_STEPS, order=order, integrator=integrator)
        upto = res.steps_run[p] if res.diverged[p, 0] < 0 else res.diverged[p, 0]
        assert sorted((s, i) for s, i in zip(*res.spikes(p)) if s < upto) == sorted(s for s in spikes if s[0] < upto)
        assert np.array_equal(res.v[p, :upto], np.array(v_ref)[:upto])
        assert np.array_equal(res.g[p, :upto], np.array(g_ref)[:upto])
        full_runs += upto == N_STEPS
        spikes_compared += sum(s[0] < upto for s in spikes)
    assert full_runs >= 5 and spikes_compared >= 300  # the comparison is about members that do something


def test_shared_neurons_and_early_exit_on_wide_lanes_equal_the_oracle():
    """Only the last neuron varies (the others are shared); the watch stops members early."""
    params, weights = population(77, 60, slice(-1, None))
    last = params.shape[1] - 1
    weights[:, last, :] = 0.0  # the varying neuron drives nobody, so the rest is shared
    watch = Watch((0, 1, 0), ((last, 1, 2),), 2)
    res = simulate_population(params, weights, N_STEPS, watch=watch)
    for p in range(0, 60, 4):
        neurons, links = member_network(params[p], weights[p])
        spikes, _, _ = oracle_run(neurons, links, N_STEPS)
        stop = res.steps_run[p]
        assert sorted(zip(*res.spikes(p))) == sorted(s for s in spikes if s[0] < stop)
        for j, nrn in enumerate((0, 1, 0)):
            if res.sequence_steps[p, j] >= 0:
                assert (res.sequence_steps[p, j], nrn) in spikes


@pytest.mark.parametrize("shared", [True, False], ids=["shared-neurons", "all-vary"])
@pytest.mark.parametrize("lanes", [16, 128], ids=["refilled-lanes", "lockstep-lanes"])
def test_a_run_without_raster_gives_the_same_watch_answers(shared, lanes, monkeypatch):
    """``spikes=False`` (what the GA objectives ask for) keeps no raster and changes no answer."""
    monkeypatch.setattr(cpg.sim.kernel, "MIN_VECTOR_LANES", 8)
    monkeypatch.setattr(cpg.sim.kernel, "MAX_LANES", lanes)
    params, weights = population(9, 70, slice(-1, None) if shared else slice(None))
    last = params.shape[1] - 1
    if shared:
        weights[:, last, :] = 0.0
    watch = Watch((0, 1, 0), ((last, 1, 2),), 2)
    full = simulate_population(params, weights, N_STEPS, watch=watch)
    bare = simulate_population(params, weights, N_STEPS, watch=watch, spikes=False)
    assert bare.raster is None
    for field in ("steps_run", "sequence_steps", "capture_steps", "diverged"):
        assert np.array_equal(getattr(bare, field), getattr(full, field)), field
    assert (full.capture_steps >= 0).sum() >= 10 and (full.steps_run < N_STEPS).sum() >= 10  # the watch did answer
    with pytest.raises(ValueError, match="kept no spikes"):
        bare.spikes(0)


def test_every_kind_of_run_uses_one_compiled_kernel():
    """Shared neurons, a watch, traces, no raster, one member or many: one argument layout, so one
    compiled kernel (each further layout costs a ~30 s compile in a fresh clone)."""
    members = 2 * MIN_VECTOR_LANES  # two workers: the parallel kernel
    params, weights = population(12, members, slice(1, None))
    weights[:, :, 0] = 0.0  # neuron 0 listens to no one: shared, and its spike list reaches the kernel
    params[:, 0, 1] = 10.0 * params[:, 0, 2] * params[:, 0, 0]  # a = 10 b vthresh: it fires
    assert simulate_population(params, weights, 200).raster[:, :, 0].any()
    shared_only = Watch(sequence=(0, 0, 0))  # q depends on the shared neuron alone: its spike list is used
    mixed = Watch(sequence=(0, 1, 0), captures=((1, 1, 2),))
    for size in (1, members):
        for kw in ({}, {"traces": True}, {"watch": shared_only, "spikes": False}, {"watch": mixed},
                   {"share_invariant": False}):
            simulate_population(params[:size], weights[:size], 200, **kw)
    for kernel in (cpg.sim.kernel._kernel_parallel, cpg.sim.kernel._kernel_serial):  # Python's entry points
        assert len(kernel.signatures) == 1, kernel.signatures


def test_a_kept_plan_serves_only_its_own_topology_and_watch():
    """Calls that share a topology reuse its plan (shared neurons, source lists); one whose shared neurons
    now vary, or whose watch differs, gets its own: each equals the run that shares nothing, bit for bit."""
    params, weights = population(31, 40, slice(-1, None))
    last = params.shape[1] - 1
    weights[:, last, :] = 0.0  # the varying neuron drives nobody: the others are shared
    watch = Watch((0, 1, 0), ((last, 1, 2),), 2)
    varied = params.copy()
    varied[1:, :2, :6] *= np.random.default_rng(5).uniform(0.5, 2.0, (len(params) - 1, 2, 6))  # neurons 0, 1 vary
    assert not np.array_equal(simulate_population(params, weights, N_STEPS).raster,
                              simulate_population(varied, weights, N_STEPS).raster)  # the change reaches the spikes
    for p, w in ((params, watch), (varied, watch), (params, Watch((1, 0, 1), ((last, 1, 2),), 2)),
                 (params, Watch([0, 1, 0], [(last, 1, 2)], 2))):  # lists: not hashable, planned every call
        kept = simulate_population(p, weights, N_STEPS, watch=w)
        alone = simulate_population(p, weights, N_STEPS, watch=w, share_invariant=False)
        assert np.array_equal(kept.raster, alone.raster)
        assert np.array_equal(kept.steps_run, alone.steps_run)
        assert np.array_equal(kept.sequence_steps, alone.sequence_steps)
        assert np.array_equal(kept.capture_steps, alone.capture_steps)
    with pytest.raises(cpg.sim.kernel.NetworkError, match="outside"):
        simulate_population(params, weights, N_STEPS, watch=Watch((0, 1, params.shape[1])))
