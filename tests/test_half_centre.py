"""Half-centre stage: RK4 check, stepped input, cycle analysis, spike-count objectives, NSGA-II."""

from pathlib import Path

import numpy as np
import pytest

from cpg.sim import reference as oracle
from cpg.errors import UserError
from cpg.protocols.half_centre import (
    SEARCH_GENES, SpikeCountSpec, count_objectives, gene_params, hco_cycles, read_bounds,
    rk4_check, run_nsga2, spike_counts, stepped_input_run, table04_networks, table11_neurons,
)
from cpg.analysis.bursts import alternation_onsets
from cpg.model.network import PARAM_FIELDS
from cpg.sim.kernel import simulate

THESIS = Path(__file__).resolve().parents[1] / "data" / "thesis"
BOUNDS = read_bounds(THESIS / "table05_nsga2_bounds.csv")


def test_rk4_check_is_the_rk4_amplification_factor_and_close_to_exp():
    """For dx/dt = x one RK4 step multiplies x by 1 + h + h^2/2 + h^3/6 + h^4/24 exactly."""
    check = rk4_check(1.0, 0.002)
    h = 0.002
    growth = 1 + h + h**2 / 2 + h**3 / 6 + h**4 / 24
    np.testing.assert_allclose(check.x, growth ** np.arange(501), rtol=1e-12)
    np.testing.assert_allclose(check.exact, np.exp(check.t))
    # global error of RK4 is O(h^4): about t e^t h^4 / 120 at t = 1
    assert check.max_rel_error == pytest.approx(h**4 / 120, rel=0.05)


def test_stepped_input_matches_the_oracle_with_a_switched_input():
    """The stitched run (zero, kernel, input-free decay) equals a plain neuron whose a is switched per step."""
    neuron = table11_neurons(THESIS / "table11_single_neuron_demo.csv")["spike_frequency_adaptation"]
    run = stepped_input_run(neuron, 24.0, t_on=0.5, t_off=2.5, duration=3.0)
    cell = oracle.PlainNeuron(neuron.vthresh, 0.0, neuron.b, neuron.ginc, neuron.d, neuron.tau, neuron.c, np.inf)
    spikes, v, g = [], [], []
    for k in range(1501):
        cell.a = 24.0 if 0.5 <= k * 0.002 < 2.5 - 1e-9 else 0.0
        if cell.step(0.0, 0.002, "split"):
            spikes.append(k)
        v.append(cell.v)
        g.append(cell.g)
    np.testing.assert_array_equal(np.flatnonzero(run.result.raster[0, :, 0]), spikes)
    np.testing.assert_allclose(run.result.v[0, :, 0], v, rtol=0, atol=1e-13)
    np.testing.assert_allclose(run.result.g[0, :, 0], g, rtol=0, atol=1e-13)
    assert run.a[249] == 0 and run.a[250] == 24.0 and run.a[1249] == 24.0 and run.a[1250] == 0


def test_table11_as_printed_cannot_fire_and_the_chosen_input_adapts():
    neuron = table11_neurons(THESIS / "table11_single_neuron_demo.csv")["spike_frequency_adaptation"]
    assert len(stepped_input_run(neuron, 10.0, t_on=0.5, t_off=2.5, duration=3.0).spike_times()) == 0
    isi = np.diff(stepped_input_run(neuron, 24.0, t_on=0.5, t_off=2.5, duration=3.0).spike_times())
    assert isi[-1] > 2 * isi[0]  # spike-frequency adaptation


def test_alternation_onsets_and_cycle_frequency_of_a_hand_built_raster():
    """CPG1 bursts start at steps 0, 12, 22, 32 (periods 12, 10, 10 steps), CPG2 bursts in between."""
    raster = np.zeros((40, 2), dtype=np.uint8)
    for start in (0, 12, 22, 32):
        raster[start:start + 3, 0] = 1
        raster[start + 5:start + 7, 1] = 1
    raster[5, 0] = 1  # CPG1 and CPG2 in the same step: CPG1 was updated first, no new CPG1 burst
    np.testing.assert_array_equal(alternation_onsets(raster, 0), [0, 12, 22, 32])
    np.testing.assert_array_equal(alternation_onsets(raster, 1), [5, 17, 27, 37])
    cy = hco_cycles(raster, h=0.01, steady_tolerance=0.01)
    np.testing.assert_allclose(cy.frequency_hz, [1 / 0.12, 10.0, 10.0])
    assert cy.steady_from_s == pytest.approx(0.12)
    assert cy.first_hz == pytest.approx(1 / 0.12)
    np.testing.assert_allclose(cy.phase_deg, [360 * 5 / 12, 180, 180])


def test_ifa2_half_centre_is_steady_from_the_first_cycle_and_ifa_is_not():
    """Thesis 10.1-10.2: plain IFA speeds up over several cycles; IFA2 holds its first frequency."""
    nets = table04_networks(THESIS / "table04_ifa2_test.csv")
    ifa = hco_cycles(simulate(nets["IFA"], 10.0).raster[0], 0.002)
    ifa2_raster = simulate(nets["IFA2"], 10.0).raster[0]
    ifa2 = hco_cycles(ifa2_raster, 0.002)
    assert ifa.frequency_hz[-1] > 1.2 * ifa.frequency_hz[0]
    assert ifa.steady_from_s > ifa.onsets_s[1]
    periods = np.diff(alternation_onsets(ifa2_raster, 0))
    assert len(periods) >= 4 and (periods == periods[0]).all()  # the same number of steps every cycle
    assert ifa2.steady_from_s == ifa2.onsets_s[0]
    np.testing.assert_allclose(ifa2.phase_deg, 180, atol=2)


def test_count_objectives_hand_checked():
    F = count_objectives(np.array([13, 15, 16, 0]), np.array([4, 5, 1, 0]))
    np.testing.assert_array_equal(F, [[4, 1], [0, 0], [1, 16], [225, 25]])


def test_spike_counts_split_the_run_at_0_168_s_like_the_oracle():
    spec = SpikeCountSpec(bounds=BOUNDS)
    genes = np.array([[150.0, 0.2736, -35.0, 1.6251], [171.8, 0.746, -17.9, 0.3535], [60.0, 0.05, -10.0, 2.0]])
    n1, n2 = spike_counts(genes, spec)
    for k, (a, ginc, d, tau) in enumerate(genes):
        neuron = dict(vthresh=0.4, a=a, b=50.0, ginc=ginc, d=d, tau=tau, c=0.0, t_reset=0.2)
        spikes, _, _ = oracle.run([neuron], [], 168)
        steps = np.array([s for s, _ in spikes])
        assert n1[k] == np.sum(steps <= 84)  # t = 0 .. 0.168 s
        assert n2[k] == np.sum((steps >= 85) & (steps <= 167))  # 0.168 < t <= 0.334 s
    assert spec.split_step == 85 and spec.n_steps == 168


def test_gene_params_fill_the_fixed_fields_and_floor_tau():
    spec = SpikeCountSpec(bounds=BOUNDS, tau_floor=1e-3)
    p = gene_params(np.array([[10.0, 0.5, -20.0, 0.0]]), spec)[0, 0]
    expected = dict(vthresh=0.4, a=10.0, b=50.0, ginc=0.5, d=-20.0, tau=1e-3, c=0.0, t_reset=0.2)
    assert dict(zip(PARAM_FIELDS, p)) == expected
    assert spec.search_bounds[SEARCH_GENES.index("tau"), 0] == 1e-3


def test_nsga2_search_is_deterministic_per_seed_and_stays_in_bounds():
    spec = SpikeCountSpec(bounds=BOUNDS)
    first = run_nsga2(spec, 7, population=8, generations=3)
    again = run_nsga2(spec, 7, population=8, generations=3)
    other = run_nsga2(spec, 8, population=8, generations=3)
    np.testing.assert_array_equal(first.genes, again.genes)
    np.testing.assert_array_equal(first.best_per_generation, again.best_per_generation)
    assert not np.array_equal(first.genes, other.genes)
    assert first.genes.shape == (8, 4) and len(first.best_per_generation) == 3
    assert (first.genes >= spec.search_bounds[:, 0]).all() and (first.genes <= spec.search_bounds[:, 1]).all()
    n1, n2 = spike_counts(first.genes, spec)
    np.testing.assert_array_equal(first.objectives, count_objectives(n1, n2))


def test_bad_bounds_table_is_named(tmp_path):
    bad = tmp_path / "bounds.csv"
    bad.write_text("parameter,min,max\na,0,200\nginc,zero,2\nd,-100,0\ntau,0,5\n")
    with pytest.raises(UserError, match=r"bounds\.csv: row 3, column 'min': 'zero' is not a number"):
        read_bounds(bad)
    bad.write_text("parameter,min,max\na,0,200\nginc,0,2\nd,-100,0\n")
    with pytest.raises(UserError, match=r"no bounds row for parameter 'tau'"):
        read_bounds(bad)
