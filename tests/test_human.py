"""The human-like controller (docs/model.md#human-like-controller): targets, fitness, wiring, pruning rule, combined network."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.readout.filter import lowpass, scale
from cpg.gait import GaitCycle
from cpg.protocols.human import (
    GENE_NAMES, INHIBITOR, MOTOR_NEURONS, ControllerFitness, JointController, Protocol, Target,
    build_network, combined_controller, combined_network, evolve_joint, load_initial_genes, load_table07, make_target,
    motor_gene_indices, mse, population_arrays, protocol_from_config, prune, right_leg_shift, samples_per_period,
)
from cpg.protocols.controller_design import Limits, batch_run
from cpg.sim.kernel import simulate, steps_for

LIMITS = Limits({"hip": (-45.0, 45.0), "knee": (120.0, 180.0)})

ROOT = Path(__file__).resolve().parents[1]
TABLE07 = ROOT / "data" / "thesis" / "table07_hco_1p5hz.csv"
TABLE16 = ROOT / "data" / "thesis" / "table16_human_controller.csv"


@pytest.fixture(scope="module")
def hco():
    return load_table07(TABLE07, t_reset=0.3)


@pytest.fixture(scope="module")
def initial():
    return load_initial_genes(TABLE16)


def sine_cycle(n=100, stride_s=1.2):
    """A cycle whose left hip is sin(2 pi phase) * 20 and knee 150 + 30 cos(2 pi phase)."""
    phase = np.arange(n) / n
    angles = {
        "left_hip_deg": 20 * np.sin(2 * np.pi * phase), "left_knee_deg": 150 + 30 * np.cos(2 * np.pi * phase),
        "right_hip_deg": -20 * np.sin(2 * np.pi * phase), "right_knee_deg": 150 - 30 * np.cos(2 * np.pi * phase),
    }
    return GaitCycle(phase=phase, stride_s=stride_s, angles=angles)


def test_samples_per_period_gives_the_thesis_67_points():
    assert samples_per_period(1.5, 0.01) == 67
    assert samples_per_period(1.0, 0.01) == 100
    with pytest.raises(UserError, match="spacing"):
        samples_per_period(1.5, 0.0)


def test_target_is_one_period_time_scaled_to_the_controller_frequency():
    cycle = sine_cycle(stride_s=1.216)
    tgt = make_target(cycle, "left", "hip", 1.5, 0.01)
    assert tgt.n == 67
    # time-scaled: 67 equal steps covering exactly one 1/1.5 s period, whatever the human stride
    np.testing.assert_allclose(np.diff(tgt.t_s), 1 / (1.5 * 67))
    np.testing.assert_allclose(tgt.t_s[-1] + 1 / (1.5 * 67), 1 / 1.5)
    # the angle at time t of the faster walk is the human angle at phase t * f
    np.testing.assert_allclose(tgt.angle_deg, 20 * np.sin(2 * np.pi * 1.5 * tgt.t_s), atol=1e-3)
    knee = make_target(cycle, "left", "knee", 3.0, 0.01)
    assert knee.n == 33
    np.testing.assert_allclose(knee.angle_deg, 150 + 30 * np.cos(2 * np.pi * 3.0 * knee.t_s), atol=1e-3)
    with pytest.raises(UserError, match="joint"):
        make_target(cycle, "left", "ankle", 1.5, 0.01)


def test_mse_on_a_hand_made_trajectory():
    human = np.array([0.0, 10.0, 20.0, 10.0])
    sim = np.array([1.0, 8.0, 23.0, 10.0])
    assert mse(human, sim) == pytest.approx((1 + 4 + 9 + 0) / 4)
    assert mse(human, human) == 0.0


def test_table_readers_follow_the_gene_order(hco, initial):
    assert (hco.a, hco.b, hco.vthresh, hco.weight, hco.t_reset) == (150, 50, 0.4, -127181, 0.3)
    assert len(GENE_NAMES) == 20
    assert initial[GENE_NAMES.index("I1_4")] == -5000000 and initial[GENE_NAMES.index("A7")] == 4
    final_knee = load_initial_genes(TABLE16, "final_knee")
    assert final_knee[GENE_NAMES.index("fc1_hz")] == pytest.approx(24.63)


def test_network_builder_wires_figure_54(hco, initial):
    net = build_network(hco, initial)
    assert net.names == ["CPG1", "CPG2", *MOTOR_NEURONS]
    W = net.weights()
    assert W[0, 1] == W[1, 0] == hco.weight
    for m in MOTOR_NEURONS:
        a_idx, w_idx, _ = motor_gene_indices(m)
        i = net.index(m)
        src = net.index(INHIBITOR[m])
        # exactly one inhibition into each motor neuron, from CPG1 (3-5) or CPG2 (6-8), none out of it
        assert np.flatnonzero(W[:, i]).tolist() == [src]
        assert W[src, i] == initial[w_idx]
        assert not W[i].any()
        nrn = net.neurons[i]
        assert nrn.a == initial[a_idx]
        assert (nrn.vthresh, nrn.b, nrn.ginc, nrn.d, nrn.tau, nrn.t_reset) == (
            hco.vthresh, hco.b, hco.ginc, hco.d, hco.tau, hco.t_reset)
    assert [INHIBITOR[m] for m in MOTOR_NEURONS] == ["CPG1"] * 3 + ["CPG2"] * 3
    # the batched arrays are the same network, member by member
    genes = np.stack([initial, initial * 1.5])
    params, weights = population_arrays(hco, genes, ("CPG4", "CPG8"))
    np.testing.assert_array_equal(params[1], build_network(hco, genes[1], ("CPG4", "CPG8")).params())
    np.testing.assert_array_equal(weights[1], build_network(hco, genes[1], ("CPG4", "CPG8")).weights())


def test_fitness_matches_an_independent_recomputation(hco, initial):
    tgt = make_target(sine_cycle(), "left", "hip", 1.5, 0.01)
    fit = ControllerFitness(hco, tgt)
    genes = np.stack([initial, initial * np.r_[np.ones(12), 2 * np.ones(6), np.ones(2)]])
    scores = fit(genes)
    # by hand: simulate one network 0 .. 2T, sum A_k spikes, filter, scale by the second period, sample
    T, h = 1 / 1.5, 0.002
    for p in range(2):
        net = build_network(hco, genes[p])
        raster = simulate(net, 2 * T).raster[0]
        summed = raster[:, 2:] @ genes[p, 12:18]
        y = lowpass(summed, h, FilterParams(genes[p, 18], genes[p, 19]))
        angle = scale(y, *tgt.range_deg, reference=y[int(round(T / h)):])
        sim = angle[[int(round((T + t) / h)) for t in tgt.t_s]]
        assert scores[p] == pytest.approx(np.mean((tgt.angle_deg - sim) ** 2), rel=1e-12)
    # a network whose summer never moves is the worst possible member
    silent = initial.copy()
    silent[12:18] = 0.0
    assert fit(silent[None])[0] == math.inf


def test_the_ga_objective_is_evaluate_without_its_arrays_bit_for_bit(hco, initial):
    """`fit(genes)` reads the raster in one compiled pass; `evaluate` sums, filters and scales in numpy."""
    tgt = make_target(sine_cycle(), "left", "knee", 1.5, 0.01)
    rng = np.random.default_rng(4)
    genes = initial[None] * np.exp(rng.normal(0.0, 0.4, (40, initial.size)))
    genes[:, 12:18] *= rng.choice([-1.0, 1.0], (40, 6))  # summer gains of both signs
    genes[3, 12:18] = 0.0  # silent summer: the worst member
    for survivors in (("CPG3", "CPG4", "CPG5", "CPG6", "CPG7", "CPG8"), ("CPG4", "CPG7")):
        fit = ControllerFitness(hco, tgt, survivors)
        fused, full = fit(genes), fit.evaluate(genes).mse
        assert fused[3] == math.inf and np.isfinite(fused).sum() >= 30
        np.testing.assert_array_equal(fused, full)


def test_a_human_seed_job_does_not_import_pandas():
    """The human seed jobs read plain tables only: pandas (0.6 s of each job's start-up) stays out."""
    code = ("import sys; import cpg.protocols.human, cpg.gait, cpg.pipeline, cpg.model.controller; "
            "print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def stub(scores):
    """An objective that scores a network by its survivors only (a lookup table)."""
    def evaluate(genes, survivors):
        return scores[tuple(survivors)] + 1.0  # "removed, not re-optimised" is worse by 1

    def reoptimise(genes, survivors):
        return genes, scores[tuple(survivors)], 3

    return evaluate, reoptimise


def genes_with_summer(A):
    genes = np.ones(len(GENE_NAMES))
    genes[12:18] = A
    return genes


def test_pruning_keeps_a_smaller_network_below_the_acceptance_mse_then_stops():
    A = [5.0, 0.3, 4.0, -0.2, 6.0, 2.0]  # CPG4 and CPG6 below 0.1 * 6
    kept = ("CPG3", "CPG5", "CPG7", "CPG8")
    evaluate, reoptimise = stub({kept: 9.0})
    genes, survivors, final, rounds = prune(genes_with_summer(A), MOTOR_NEURONS, 6.0, evaluate, reoptimise)
    assert survivors == kept and final == 9.0
    assert len(rounds) == 1 and rounds[0].accepted and rounds[0].removed == ("CPG4", "CPG6")
    assert (rounds[0].mse_before, rounds[0].mse_removed, rounds[0].mse_after) == (6.0, 10.0, 9.0)
    # the removed neurons' summer weights are zeroed in the vector
    assert genes[motor_gene_indices("CPG4")[2]] == 0 and genes[motor_gene_indices("CPG6")[2]] == 0
    # no weight of the survivors is below 10 % of the largest: the loop ended without a second round


def test_pruning_reverts_when_the_smaller_network_is_too_poor():
    A = [5.0, 0.3, 4.0, 5.0, 6.0, 2.0]
    evaluate, reoptimise = stub({("CPG3", "CPG5", "CPG6", "CPG7", "CPG8"): 14.0})  # not < 14
    start = genes_with_summer(A)
    genes, survivors, final, rounds = prune(start, MOTOR_NEURONS, 7.0, evaluate, reoptimise)
    assert survivors == MOTOR_NEURONS and final == 7.0
    np.testing.assert_array_equal(genes, start)
    assert len(rounds) == 1 and not rounds[0].accepted


def test_pruning_repeats_while_rounds_are_accepted():
    # after re-optimisation the genes change so that another neuron falls below 10 %
    def evaluate(genes, survivors):
        return 0.0

    def reoptimise(genes, survivors):
        g = genes.copy()
        if "CPG5" in survivors:
            g[motor_gene_indices("CPG5")[2]] = 0.01
        return g, 1.0 + 6 - len(survivors), 1

    A = [5.0, 0.3, 4.0, 5.0, 6.0, 2.0]
    _, survivors, final, rounds = prune(genes_with_summer(A), MOTOR_NEURONS, 0.5, evaluate, reoptimise)
    assert [r.removed for r in rounds] == [("CPG4",), ("CPG5",)]
    assert survivors == ("CPG3", "CPG6", "CPG7", "CPG8") and final == 3.0


def test_combined_network_left_leg_spikes_equal_the_separate_networks(hco, initial):
    hip = JointController("hip", ("CPG3", "CPG5", "CPG8"), initial, (-20.0, 21.0))
    knee_genes = load_initial_genes(TABLE16, "final_knee")
    knee = JointController("knee", ("CPG3", "CPG6", "CPG7", "CPG8"), knee_genes, (110.0, 180.0))
    net = combined_network(hco, [hip, knee])
    assert net.n == 2 + 2 * (3 + 4)
    run = simulate(net, 2.0).raster[0]
    for ctl in (hip, knee):
        alone = simulate(build_network(hco, ctl.genes, ctl.survivors), 2.0).raster[0]
        cols = [net.index(f"left_{ctl.joint}_{m}") for m in ctl.survivors]
        np.testing.assert_array_equal(run[:, cols], alone[:, 2:])
        # the right leg's copies are inhibited by the other half-centre neuron
        for m in ctl.survivors:
            src = np.flatnonzero(net.weights()[:, net.index(f"right_{ctl.joint}_{m}")])
            assert [net.names[s] for s in src] == [{"CPG1": "CPG2", "CPG2": "CPG1"}[INHIBITOR[m]]]
    # the controller's readout names the network's neurons and the evolved summer weights
    ctl = combined_controller(hco, [hip, knee], LIMITS, 0.02, None)
    joints = {j.name: j for j in ctl.joints}
    assert set(joints) == {"left_hip", "left_knee", "right_hip", "right_knee"}
    assert dict(joints["right_knee"].terms)["right_knee_CPG7"] == knee_genes[motor_gene_indices("CPG7")[2]]
    assert joints["left_hip"].range_deg == (-20.0, 21.0)
    assert joints["left_knee"].limits_deg == (110.0, 180.0)  # the data's knee bends past the RedBot default


def test_bad_gene_vectors_are_one_line_errors(hco):
    tgt = Target("hip", "left", 1.5, np.arange(67) / (67 * 1.5), np.zeros(67))
    with pytest.raises(UserError, match="20"):
        ControllerFitness(hco, tgt)(np.ones((2, 19)))
    bad = np.ones((1, 20))
    bad[0, 1] = np.nan
    with pytest.raises(UserError, match="a4"):
        ControllerFitness(hco, tgt)(bad)
    with pytest.raises(UserError, match="survivors"):
        ControllerFitness(hco, tgt, ("CPG9",))


def test_combined_legs_share_the_fitness_gains_and_the_right_leg_is_the_left_half_a_period_later(hco, initial):
    hip = JointController("hip", ("CPG3", "CPG5", "CPG8"), initial, (-20.0, 21.0))
    knee_genes = load_initial_genes(TABLE16, "final_knee")
    knee = JointController("knee", ("CPG3", "CPG6", "CPG7", "CPG8"), knee_genes, (110.0, 180.0))
    T = 1 / 1.5
    ctl = combined_controller(hco, [hip, knee], LIMITS, 0.02, None)
    net = ctl.network
    angles = batch_run(ctl, steps_for(10 * T, net.h)).angles_deg
    for ctl in (hip, knee):
        # the left leg is exactly what the fitness scored (same spikes, gains from the second period)
        tgt = Target(ctl.joint, "left", 1.5, np.arange(67) / (67 * 1.5), np.linspace(*ctl.range_deg, 67))
        fitness = ControllerFitness(hco, tgt, ctl.survivors).evaluate(ctl.genes).angle[0]
        left, right = angles[f"left_{ctl.joint}"], angles[f"right_{ctl.joint}"]
        np.testing.assert_allclose(left[: len(fitness)], fitness, rtol=1e-12, atol=1e-9)
        # past the start-up, the right leg is the left one half the oscillator's period (343 steps,
        # odd: 171 or 172 steps) later, to within the left leg's largest change in one 2 ms step
        a, b = int(6 * T / net.h), int(9 * T / net.h)
        deviation = min(np.max(np.abs(right[a + d:b + d] - left[a:b])) for d in (171, 172))
        assert deviation <= np.max(np.abs(np.diff(left[a:b])))


def test_refinement_uses_its_own_ga_settings_and_the_thesis_protocol_does_not(hco, initial):
    cycle = sine_cycle()
    tgt = make_target(cycle, "left", "hip", 1.5, 0.01)
    ga = {"population": 10, "truncation": 0.2, "sigma_initial": 0.5, "sigma_min": 0.001, "sigma_max": 2.0}
    protocol = Protocol(threshold=-1.0, max_generations=2, accept_below=-1.0, ga=ga, refine_threshold=-1.0,
                        refine_generations=2, refine_restarts=2, refine_ga={"sigma_initial": 1.7, "sigma_min": 1.7},
                        max_neurons=6)
    run = evolve_joint(hco, tgt, initial, protocol, np.random.default_rng(3))
    bred = {part: [r["sigma"] for r in run.history if r["part"] == part and r["generation"] == 2]
            for part in ("evolve", "refine")}
    assert bred["evolve"] == [0.5]
    assert bred["refine"] == [1.7, 1.7]  # two restarts, each bred with the refinement's sigma
    assert run.refined.mse <= run.pruned.mse  # elitism: refining never loses ground


def test_protocol_reads_the_refinement_overrides_from_the_config():
    with open(ROOT / "config" / "config.yaml") as fh:
        section = yaml.safe_load(fh)["human"]
    section["refine"]["ga"] = {"sigma_min": 0.07}
    p = protocol_from_config(section, "knee")
    assert p.refine_ga == {"sigma_min": 0.07}
    assert p.ga == section["ga"] and p.max_neurons == section["refine"]["max_neurons"]["knee"]


def shifted_legs(shift, period_steps=343, n=steps_for(4 / 1.5, 0.002), noise=0.0, seed=0):
    """Two joints, each a periodic wave of `period_steps`; the right leg is the left one `shift` steps later."""
    waves = {"hip": lambda k: 20 * np.sin(2 * np.pi * k / period_steps) + 5 * np.sin(4 * np.pi * k / period_steps),
             "knee": lambda k: 150 + 30 * np.cos(2 * np.pi * k / period_steps) - 8 * np.sin(6 * np.pi * k / period_steps)}
    k = np.arange(n)
    rng = np.random.default_rng(seed)
    angles = {}
    for joint, wave in waves.items():
        angles[f"left_{joint}"] = wave(k) + noise * rng.standard_normal(n)
        angles[f"right_{joint}"] = wave(k - shift) + noise * rng.standard_normal(n)
    # CPG1: a burst of 16 spikes 4 steps apart at the start of every oscillator period
    spikes = np.concatenate([start + 4 * np.arange(16) for start in range(10, n - 64, period_steps)])
    return angles, spikes


@pytest.mark.parametrize("shift", [154, 171, 172, 187])
def test_right_leg_shift_recovers_a_known_shift(shift):
    T, h = 1 / 1.5, 0.002
    angles, spikes = shifted_legs(shift)
    legs = right_leg_shift(angles, spikes, h, T, duration_s=4 * T)
    # half = round(T / 2 / h) = round(166.67); the search covers 167 +- 20 steps
    assert legs.half_period_steps == 167
    assert legs.shift_steps == shift
    assert legs.oscillator_period_steps == 343
    # the right leg is exactly the left one `shift` steps later: no deviation, over the whole run or the last period
    assert legs.deviation_deg == {"hip": 0.0, "knee": 0.0}
    assert legs.last_period_deviation_deg == {"hip": 0.0, "knee": 0.0}
    if shift != 167:
        assert min(legs.half_period_deviation_deg.values()) > 0


def test_right_leg_shift_survives_noise_and_rejects_a_short_tail():
    T, h = 1 / 1.5, 0.002
    angles, spikes = shifted_legs(176, noise=0.05, seed=4)
    legs = right_leg_shift(angles, spikes, h, T, duration_s=4 * T)
    assert legs.shift_steps == 176
    # what remains is the noise: |difference of two N(0, 0.05) samples| stays far below a one-step error (~0.5 deg)
    assert max(legs.deviation_deg.values()) < 0.4
    off_by_one = {j: np.max(np.abs(angles[f"right_{j}"][300 + 177:1100 + 177] - angles[f"left_{j}"][300:1100]))
                  for j in ("hip", "knee")}
    assert min(off_by_one.values()) > max(legs.deviation_deg.values())
    with pytest.raises(UserError, match="tail_steps"):
        right_leg_shift(angles, spikes, h, T, search_steps=30, tail_steps=25)
