"""The human GA searches only where a controller may be (issue 27): its gene bounds keep every
member's filter in (0, Nyquist), so the best member always builds. Checked by a GA pulled hard
towards the invalid region (the issue's 567.5 Hz fc1), and by random genes at, inside and past the
bounds: inside the bounds is exactly where the controller's own checks accept the genes."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cpg.errors import UserError
from cpg.protocols.human.combined import joint_mapping
from cpg.protocols.human.evolve import gene_bounds, optimise
from cpg.protocols.human.network import GENE_NAMES, MOTOR_NEURONS, _gene, build_network, load_table07
from cpg.protocols.human.records import JointController
from cpg.search.ga import BreederGA, Search, Termination

DATA = Path(__file__).resolve().parents[1] / "data" / "thesis"
H = 0.002
NYQUIST = 1.0 / (2 * H)
FC = [_gene("fc1_hz"), _gene("fc2_hz")]


@pytest.fixture(scope="module")
def hco():
    return load_table07(DATA / "table07_hco_1p5hz.csv", t_reset=0.3)


def buildable(hco, genes) -> None:
    """What `joint_controller` refuses before it simulates: the network and its readout against the step."""
    net = build_network(hco, genes, MOTOR_NEURONS)
    joint_mapping([JointController("hip", MOTOR_NEURONS, np.asarray(genes), (-30.0, 30.0))], ["left"],
                  plain_names=True).check_against(net)


def start_genes() -> np.ndarray:
    g = np.empty(len(GENE_NAMES))
    g[:6] = [40.0, 60.0, 20.0, 50.0, 30.0, 45.0]  # tonic inputs
    g[6:12] = -2.0  # inhibitions
    g[12:18] = [1.0, -1.0, 0.5, -0.5, 2.0, -2.0]  # summer weights
    g[FC] = [15.0, 1.0]  # table16's initial cut-offs
    return g


class PullingFitness:
    """A stand-in objective that rewards cut-offs moving one way without limit (as the issue's run did)."""

    survivors = MOTOR_NEURONS
    h = H

    def __init__(self, direction: float):
        self.direction = direction
        self.members: list[np.ndarray] = []

    def __call__(self, genes: np.ndarray) -> np.ndarray:
        self.members.append(genes.copy())
        return -self.direction * np.log(genes[:, FC]).sum(axis=1)


@pytest.mark.parametrize("direction", [1.0, -1.0], ids=["towards Nyquist", "towards 0 Hz"])
def test_a_ga_pulled_out_of_the_valid_region_stays_in_it_and_its_best_builds(hco, direction):
    fitness = PullingFitness(direction)
    ga = Search(BreederGA(population=16, sigma_initial=2.0, sigma_max=20.0), Termination(-np.inf, 40))
    best = optimise(fitness, start_genes(), ga, np.random.default_rng(7))
    fc = np.concatenate(fitness.members)[:, FC]  # every member the objective simulated
    assert np.all(fc > 0) and np.all(fc < NYQUIST)
    if direction > 0:  # the pull drove it to the bound (without the bounds the GA went to fc = inf)
        assert best.genes[FC].min() > 0.99 * NYQUIST
    else:
        assert best.genes[FC].max() < 1e-3
    buildable(hco, best.genes)


def test_the_issues_member_is_refused_by_the_check_the_bounds_respect(hco):
    genes = start_genes()
    genes[_gene("fc1_hz")] = 567.5
    with pytest.raises(UserError, match="fc1 = 567.5 Hz is not below the Nyquist frequency 250 Hz"):
        buildable(hco, genes)


TINY = float(np.finfo(float).tiny)
BELOW = float(np.nextafter(NYQUIST, 0.0))
limits = st.one_of(st.sampled_from([TINY, BELOW, NYQUIST, 0.0, -1.0, 567.5, float(np.nextafter(NYQUIST, 1e9))]),
                   st.floats(min_value=TINY, max_value=BELOW))


@settings(max_examples=80, deadline=None, derandomize=True)
@given(fc1=limits, fc2=limits, scale=st.floats(min_value=1e-6, max_value=1e6), seed=st.integers(0, 2**32 - 1))
def test_inside_the_bounds_is_where_the_controller_builds(hco, fc1, fc2, scale, seed):
    rng = np.random.default_rng(seed)
    genes = start_genes() * scale ** rng.uniform(-1, 1, len(GENE_NAMES))  # every other gene: any magnitude, its sign
    genes[FC] = [fc1, fc2]
    lower, upper = gene_bounds(H)
    valid = bool(np.all((lower <= genes) & (genes <= upper)))
    assert valid == (0 < fc1 < NYQUIST and 0 < fc2 < NYQUIST)
    if valid:
        buildable(hco, genes)
    else:
        with pytest.raises(UserError, match="fc1|fc2|cut-off"):
            buildable(hco, genes)
