"""cpg.model.builders: one half-centre for every stage, and the one t_reset rule."""

import pytest

from cpg.errors import UserError
from cpg.model.builders import half_centre, neuron
from cpg.model.network import Network, NetworkError, t_reset_for
from cpg.protocols.human import HalfCentre, build_network
from cpg.protocols.human.network import load_stage1_row
from cpg.model.topologies import stage_oscillator
from cpg.search.objectives import STAGE1_GENES, stage1_network

GENES = {"vthresh": 0.4, "a": 2.3, "b": 50.0, "ginc": 40.0, "d": 0.5, "tau": 0.08, "I12": -900.0}


def test_the_stage1_arrays_and_the_builder_give_the_same_half_centre():
    """The GA's array path (stage1_network) and the shared builder describe one network."""
    f = 1.5
    from_arrays = stage1_network([GENES[g] for g in STAGE1_GENES], f)
    params = {k: GENES[k] for k in ("vthresh", "a", "b", "ginc", "d", "tau")} | {"c": 0.0, "t_reset": 11 / 36}
    neurons, links = half_centre(params, GENES["I12"])
    built = Network(tuple(neurons), tuple(links), name=from_arrays.name)
    assert built.neurons == from_arrays.neurons
    assert sorted(built.connections, key=str) == sorted(from_arrays.connections, key=str)


def test_the_human_half_centre_is_the_builders_pair():
    hco = HalfCentre(0.4, 2.3, 50.0, 40.0, 0.5, 0.08, 0.0, 0.3, -900.0, 1.5)
    net = build_network(hco, [1.0] * 6 + [-100.0] * 6 + [1.0] * 6 + [10.0, 2.0], survivors=("CPG3",))
    neurons, links = half_centre(hco.params(), -900.0)
    assert net.neurons[:2] == tuple(neurons) and net.connections[:2] == tuple(links)


def test_builder_defaults_and_checks():
    neurons, links = half_centre({"vthresh": 1, "a": 1, "b": 1, "ginc": 1, "d": 1, "tau": 1}, -5.0, -7.0)
    assert neurons[0].c == 0.0 and neurons[0].t_reset is None  # plain IFA
    assert [(c.source, c.target, c.weight) for c in links] == [("CPG1", "CPG2", -5.0), ("CPG2", "CPG1", -7.0)]
    with pytest.raises(UserError, match="missing parameter"):
        neuron("X", {"vthresh": 1.0})
    with pytest.raises(UserError, match="unknown parameter"):
        neuron("X", {**GENES})


@pytest.mark.parametrize("f", [0.5, 1.5, 3.5])
def test_one_t_reset_rule(f, tmp_path):
    assert t_reset_for(f) == pytest.approx(11 / (24 * f), rel=1e-15)
    assert stage_oscillator(GENES, f)["t_reset"] == t_reset_for(f)
    table = tmp_path / "stage1.csv"
    table.write_text("frequency_hz," + ",".join(STAGE1_GENES) + "\n" + f"{f}," + ",".join(str(GENES[g]) for g in STAGE1_GENES) + "\n")
    assert load_stage1_row(table, f).t_reset == t_reset_for(f)
    with pytest.raises(NetworkError):
        t_reset_for(0.0)
