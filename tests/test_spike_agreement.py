"""Spike agreement between two runs (firmware and precision checks) against a plain-Python greedy matcher."""

from __future__ import annotations

import numpy as np

from cpg.firmware.compare import spike_agreement


def greedy_hits(ref: list[int], test: list[int], tol: int) -> int:
    """Each reference spike, in time order, takes the nearest free test spike within tol (earlier on a tie)."""
    free = sorted(test)
    hits = 0
    for t in sorted(ref):
        reach = [s for s in free if abs(s - t) <= tol]
        if reach:
            free.remove(min(reach, key=lambda s: (abs(s - t), s)))
            hits += 1
    return hits


def test_agreement_matches_a_plain_greedy_matcher_on_jittered_rasters():
    rng = np.random.default_rng(3)
    for trial in range(30):
        steps, neurons = 400, 4
        ref = (rng.random((steps, neurons)) < 0.05).astype(np.uint8)
        test = np.zeros_like(ref)
        for k, i in zip(*np.nonzero(ref)):
            if rng.random() < 0.1:
                continue  # a lost spike
            test[min(steps - 1, max(0, k + rng.integers(-3, 4) * (rng.random() < 0.4))), i] = 1
        test[rng.integers(0, steps, 3), rng.integers(0, neurons, 3)] = 1  # extra spikes
        exact, w1, w2, first = spike_agreement(ref, test)
        n = ref.sum()
        for tol, got in ((0, exact), (1, w1), (2, w2)):
            want = sum(greedy_hits(list(np.flatnonzero(ref[:, i])), list(np.flatnonzero(test[:, i])), tol)
                       for i in range(neurons)) / n
            assert got == want, (trial, tol)
        differ = np.flatnonzero((ref != test).any(axis=1))
        assert first == (int(differ[0]) if differ.size else None)


def test_identical_runs_agree_fully():
    ref = np.eye(5, dtype=np.uint8)
    assert spike_agreement(ref, ref.copy()) == (1.0, 1.0, 1.0, None)
    shifted = np.roll(ref, 1, axis=0)
    exact, w1, _, first = spike_agreement(ref, shifted)
    assert exact == 0.0 and w1 == 0.8 and first == 0  # the last spike wraps to step 0: 4 of 5 within one step
