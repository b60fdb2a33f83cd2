"""The stage objectives: hand-built spike trains, the kernel's Watch against a plain replay."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cpg.sim.kernel

from cpg.model.network import NetworkError
from cpg.sim.kernel import Watch, simulate, simulate_population, steps_for
from cpg.search.objectives import (
    STAGE1_GENES,
    STAGE2_GENES,
    events_from_spikes,
    oscillation_fitness,
    oscillations,
    phase_fitness,
    phases,
    stage1_arrays,
    stage1_network,
    stage2_arrays,
    stage2_network,
    t_reset_for,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "thesis"
H = 0.002
C1, C2, C3 = 0, 1, 2
TABLE12 = pd.read_csv(DATA / "table12_stage1_frequency.csv")


def oscillator(f: float) -> np.ndarray:
    return TABLE12[np.isclose(TABLE12.frequency_hz, f)][list(STAGE1_GENES)].to_numpy(float)[0]


def fitness_of(events, f: float) -> float:
    c2s, c1s, c1e, _ = events.times(H)
    return float(oscillation_fitness(c2s, c1s, c1e, f))


# ---- the state machine on hand-built spike trains -------------------------------------


def test_normal_cycle_gives_the_event_steps_and_zero_error():
    # CPG1 fires at q = 0 (ignored), CPG2 starts the cycle, CPG2 again at q = 1 (ignored),
    # CPG1 half-way, CPG2 ends the cycle; later spikes are after the stop.
    spikes = [(3, C1), (10, C2), (60, C2), (135, C1), (140, C1), (260, C2), (300, C1), (400, C2)]
    ev = events_from_spikes(spikes)
    assert (ev.cpg2start, ev.cpg1start, ev.cpg1end) == (10, 135, 260)
    # 125 steps = 0.25 s each half: exactly half a period of 2 Hz
    assert fitness_of(ev, 2.0) == pytest.approx(0.0, abs=1e-20)
    # at 1 Hz both halves are 0.25 s short of 0.5 s: 2 * 0.25^2
    assert fitness_of(ev, 1.0) == pytest.approx(0.125, rel=1e-12)


def test_no_oscillation_costs_the_penalty_and_unset_times_count_as_zero():
    ev = events_from_spikes([(k, C1) for k in range(0, 500, 4)])  # CPG1 alone, as table10's trial does
    assert (ev.cpg2start, ev.cpg1start, ev.cpg1end) == (None, None, None)
    f = 0.5  # T/2 = 1 s; all times 0 -> both errors (1 - 0)^2
    assert fitness_of(ev, f) == pytest.approx(1.0 + 1.0 + 10000.0)
    ev = events_from_spikes([(50, C2), (300, C1)])  # a cycle that never ends within the window
    assert ev.cpg1end is None
    # error1 = (1 - 0.5)^2; error2 = (1 - (0 - 0.6))^2 because CPG1end counts as 0 s
    assert fitness_of(ev, f) == pytest.approx(0.25 + 1.6**2 + 10000.0, rel=1e-12)


def test_cpg3_before_cpg1_costs_the_early_phase_penalty():
    ev = events_from_spikes([(10, C2), (12, C3), (50, C1), (90, C2)])
    assert (ev.cpg1start, ev.cpg3start) == (50, 12)
    f = 1.0
    phase = 360 * (12 - 50) * H * f  # -27.36 deg
    _, c1s, _, c3s = ev.times(H)
    assert float(phase_fitness(c1s, c3s, f, 90.0)) == pytest.approx((90 - phase) ** 2 + 100000.0, rel=1e-12)


def test_cpg3_spikes_at_q0_and_after_the_first_are_ignored():
    spikes = [(2, C3), (5, C3), (10, C2), (50, C1), (75, C3), (80, C3), (90, C2), (95, C3)]
    ev = events_from_spikes(spikes)
    assert ev.cpg3start == 75
    _, c1s, _, c3s = ev.times(H)
    # 25 steps at 2 Hz: 360 * 0.05 * 2 = 36 deg, no penalty
    assert float(phase_fitness(c1s, c3s, 2.0, 36.0)) == pytest.approx(0.0, abs=1e-20)
    assert events_from_spikes([(10, C2), (50, C1), (90, C2), (95, C3)]).cpg3start is None  # after the stop


def test_spikes_in_one_step_are_seen_in_neuron_order():
    # CPG1 (neuron 0) is checked before CPG2 moves q to 1, so CPG1's spike in that step
    # does not count; CPG3 (neuron 2) comes after CPG2 and is already seen at q = 1.
    ev = events_from_spikes([(10, C2), (10, C1), (10, C3), (20, C1), (30, C2)])
    assert (ev.cpg2start, ev.cpg1start, ev.cpg1end, ev.cpg3start) == (10, 20, 30, 10)
    assert events_from_spikes([(30, C2)], n_steps=30).cpg2start is None  # window is steps 0..n_steps-1


# ---- the kernel (Watch, early exit) against the plain replay --------------------------


def mutated(trial: np.ndarray, P: int, rng: np.random.Generator) -> np.ndarray:
    """The GA's population: the trial and P-1 copies with every gene times U(0, 5)."""
    genes = np.repeat(trial[None], P, axis=0)
    genes[1:] *= rng.uniform(0.0, 5.0, size=(P - 1, trial.size))
    return genes


@pytest.mark.parametrize("f", [0.75, 1.5, 2.5])
def test_oscillations_equal_a_replay_of_the_full_run(f):
    rng = np.random.default_rng(int(f * 100))
    genes = mutated(oscillator(f), 48, rng)
    scores = oscillations(genes, f)
    params, weights = stage1_arrays(genes, f)
    full = simulate_population(params, weights, steps_for(2 / f, H))
    complete = 0
    for p in range(len(genes)):
        if full.diverged[p, 0] >= 0:
            assert scores.diverged[p] and scores.fitness[p] == math.inf
            continue
        ev = events_from_spikes(zip(*full.spikes(p)))
        c2s, c1s, c1e, _ = ev.times(H)
        np.testing.assert_array_equal(
            [scores.cpg2start[p], scores.cpg1start[p], scores.cpg1end[p]], [c2s, c1s, c1e]
        )
        assert scores.fitness[p] == fitness_of(ev, f)
        complete += ev.cpg1end is not None
    assert complete >= 8 and complete < len(genes)  # both outcomes exercised


@pytest.mark.parametrize("f,p_deg", [(1.0, 90.0), (2.0, 45.0)])
@pytest.mark.parametrize("i23_scale", [1.0, 1000.0])
def test_phases_equal_a_replay_of_the_full_run(f, p_deg, i23_scale):
    rng = np.random.default_rng(int(f * 10 + p_deg))
    t13 = pd.read_csv(DATA / "table13_stage2_phase.csv")
    row = t13[np.isclose(t13.frequency_hz, f) & np.isclose(t13.phase_deg, p_deg)]
    trial = row[list(STAGE2_GENES)].to_numpy(float)[0]
    trial[6] /= i23_scale
    genes = mutated(trial, 40, rng)
    scores = phases(genes, oscillator(f), f, p_deg, i23_scale=i23_scale)
    params, weights = stage2_arrays(genes, oscillator(f), f, i23_scale)
    full = simulate_population(params, weights, steps_for(2 / f, H))
    captured = 0
    for p in range(len(genes)):
        if full.diverged[p, 0] >= 0:
            assert scores.fitness[p] == math.inf
            continue
        ev = events_from_spikes(zip(*full.spikes(p)))
        _, c1s, _, c3s = ev.times(H)
        np.testing.assert_array_equal([scores.cpg1start[p], scores.cpg3start[p]], [c1s, c3s])
        assert scores.fitness[p] == float(phase_fitness(c1s, c3s, f, p_deg))
        captured += ev.cpg3start is not None
    assert captured >= 8


def test_diverging_members_score_infinity_and_the_rest_is_unaffected():
    genes = np.repeat(oscillator(2.0)[None], 3, axis=0)
    genes[1, 2] = 5000.0  # b: h * b = 10, far beyond RK4's stability limit
    scores = oscillations(genes, 2.0)
    assert list(scores.diverged) == [False, True, False]
    assert scores.fitness[1] == math.inf
    assert scores.fitness[0] == scores.fitness[2] < 9e-6


def test_network_builders_match_the_population_arrays():
    f = 1.5
    net1 = stage1_network(oscillator(f), f)
    params, weights = stage1_arrays(oscillator(f), f)
    np.testing.assert_array_equal(net1.params(), params[0])
    np.testing.assert_array_equal(net1.weights(), weights[0])
    assert net1.names == ["CPG1", "CPG2"] and net1.neurons[0].t_reset == t_reset_for(f) == 11 / 36
    cpg3 = np.array([13.01, 13733.55, 9.67, 1.09, -3090.52, 1225.82, -235.84])
    net2 = stage2_network(oscillator(f), cpg3, f, i23_scale=1000.0)
    params, weights = stage2_arrays(cpg3, oscillator(f), f, 1000.0)
    np.testing.assert_array_equal(net2.params(), params[0])
    np.testing.assert_array_equal(net2.weights(), weights[0])
    assert net2.weights()[1, 2] == pytest.approx(-235840.0)
    assert [(c.source, c.target) for c in net2.connections] == [("CPG1", "CPG2"), ("CPG2", "CPG1"), ("CPG2", "CPG3")]
    # the single-network simulator and the objective see the same spikes
    res = simulate(net1, 2 / f)
    ev = events_from_spikes(zip(*res.spikes(0)))
    assert fitness_of(ev, f) == oscillations(oscillator(f), f).fitness[0]


def test_bad_objective_input_is_one_clear_error():
    with pytest.raises(NetworkError, match="frequency"):
        oscillations(oscillator(1.0), 0.0)
    with pytest.raises(NetworkError, match="shape"):
        oscillations(np.ones((4, 6)), 1.0)
    genes = np.repeat(oscillator(1.0)[None], 2, axis=0)
    genes[1, 3] = np.nan
    with pytest.raises(NetworkError, match="member 1, gene 'ginc'"):
        oscillations(genes, 1.0)


@pytest.mark.parametrize("integrator,traces", [("split", False), ("joint", True)])
def test_shared_oscillator_shortcut_changes_nothing(integrator, traces):
    """Stage 2 shares CPG1/CPG2 across members and reads q from the shared run; it must equal the plain path."""
    rng = np.random.default_rng(5)
    t13 = pd.read_csv(DATA / "table13_stage2_phase.csv")
    trial = t13[list(STAGE2_GENES)].to_numpy(float)[5]
    genes = mutated(trial, 70, rng)
    params, weights = stage2_arrays(genes, oscillator(1.25), 1.25)
    watch = Watch((C2, C1, C2), ((C3, 1, 2),), 2)
    runs = [
        simulate_population(params, weights, 1601, watch=watch, integrator=integrator, traces=traces, share_invariant=s)
        for s in (True, False)
    ]
    for field in ("raster", "steps_run", "sequence_steps", "capture_steps", "diverged") + (("v", "g") if traces else ()):
        np.testing.assert_array_equal(getattr(runs[0], field), getattr(runs[1], field), err_msg=field)
    assert len(set(runs[0].steps_run)) > 5  # members stopped at many different steps


def test_a_diverging_shared_oscillator_makes_every_member_diverge_at_the_same_place():
    osc = oscillator(1.0).copy()
    osc[2] = 2000.0  # b: h * b = 4 > 2.79, the shared half-centre blows up
    genes = mutated(np.array([15.65, 566.12, 6.86, 0.41, -974.08, 5.14, -22924]), 30, np.random.default_rng(2))
    params, weights = stage2_arrays(genes, osc, 1.0)
    watch = Watch((C2, C1, C2), ((C3, 1, 2),), 2)
    shared, plain = (simulate_population(params, weights, 1001, watch=watch, share_invariant=s) for s in (True, False))
    assert (shared.diverged[:, 0] >= 0).all()
    np.testing.assert_array_equal(shared.diverged, plain.diverged)
    np.testing.assert_array_equal(shared.steps_run, plain.steps_run)
    np.testing.assert_array_equal(shared.raster, plain.raster)
    assert np.isinf(phases(genes, osc, 1.0, 90.0).fitness).all()


def test_lane_refill_changes_nothing(monkeypatch):
    """With few lanes per worker, finished members hand their lane to the next one: same results."""
    rng = np.random.default_rng(8)
    genes = mutated(oscillator(1.75), 70, rng)
    params, weights = stage1_arrays(genes, 1.75)
    watch = Watch((C2, C1, C2))
    wide = simulate_population(params, weights, 1200, watch=watch, traces=True)
    monkeypatch.setattr(cpg.sim.kernel, "MAX_LANES", 8)
    assert cpg.sim.kernel._schedule(70)[0] == 8
    narrow = simulate_population(params, weights, 1200, watch=watch, traces=True)
    for field in ("raster", "steps_run", "sequence_steps", "capture_steps", "diverged", "v", "g"):
        np.testing.assert_array_equal(getattr(wide, field), getattr(narrow, field), err_msg=field)
    assert len(set(wide.steps_run)) > 5  # members finished at many different steps
    # and the stage-2 path (shared oscillator, q from the shared run)
    t13 = pd.read_csv(DATA / "table13_stage2_phase.csv")
    cpg3 = mutated(t13[list(STAGE2_GENES)].to_numpy(float)[12], 70, rng)
    monkeypatch.setattr(cpg.sim.kernel, "MAX_LANES", 128)
    wide = phases(cpg3, oscillator(2.0), 2.0, 45.0)
    monkeypatch.setattr(cpg.sim.kernel, "MAX_LANES", 8)
    narrow = phases(cpg3, oscillator(2.0), 2.0, 45.0)
    np.testing.assert_array_equal(wide.fitness, narrow.fitness)
    np.testing.assert_array_equal(wide.cpg3start, narrow.cpg3start)
