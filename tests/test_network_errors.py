"""Bad network input: one clear line naming the neuron/field, before any numba code runs.

Every case of issue 2 item 6 is checked twice: through `load_network` (NetworkError)
and through `cpg simulate` (exit status 1, a runtime error; one line on stderr, no traceback).
"""

from __future__ import annotations

import math

import pytest
import yaml
from numba.core.registry import CPUDispatcher

import cpg.commands.simulate
import cpg.sim.stream
import cpg.sim.kernel
from cpg.cli import main
from cpg.model.network import NetworkError, load_network, network_from_dict

GOOD = """\
h: 0.002
order: gauss-seidel
integrator: split
neurons:
  - {name: CPG1, vthresh: 0.4, a: 10, b: 20, ginc: 0.015, d: -25.94, tau: 1.63, c: 0, t_reset: 0.3}
  - {name: CPG2, vthresh: 0.4, a: 10, b: 20, ginc: 0.015, d: -25.94, tau: 1.63, c: 0, t_reset: 0.3}
connections:
  - {source: CPG1, target: CPG2, weight: -2000}
  - {source: CPG2, target: CPG1, weight: -2000}
"""

CPG2_LINE = "  - {name: CPG2, vthresh: 0.4, a: 10, b: 20, ginc: 0.015, d: -25.94, tau: 1.63, c: 0, t_reset: 0.3}"

# (case, edit of the good file, fragments the message must contain)
CASES = [
    ("unknown neuron in a link", ("target: CPG1", "target: CPG9"), ["connection 1", "unknown neuron 'CPG9'"]),
    ("missing field", (" tau: 1.63, c: 0, t_reset: 0.3}\nconnections", " c: 0, t_reset: 0.3}\nconnections"),
     ["neuron 'CPG2'", "missing field 'tau'"]),
    ("NaN", (CPG2_LINE, CPG2_LINE.replace("a: 10", "a: .nan")), ["neuron 'CPG2'", "field 'a'", "finite"]),
    ("inf", ("weight: -2000}\n  - {source: CPG2", "weight: -.inf}\n  - {source: CPG2"),
     ["connection 0", "field 'weight'", "finite"]),
    ("h = 0", ("h: 0.002", "h: 0"), ["h must be > 0"]),
    ("h < 0", ("h: 0.002", "h: -0.002"), ["h must be > 0"]),
    ("tau = 0", (CPG2_LINE, CPG2_LINE.replace("tau: 1.63", "tau: 0")), ["neuron 'CPG2'", "tau must not be 0"]),
    ("self-link", ("{source: CPG2, target: CPG1", "{source: CPG2, target: CPG2"), ["CPG2 -> CPG2", "itself"]),
    ("unknown order", ("order: gauss-seidel", "order: seidel"), ["unknown order 'seidel'", "gauss-seidel, jacobi"]),
    ("unknown integrator", ("integrator: split", "integrator: euler"), ["unknown integrator 'euler'", "split, joint"]),
    ("not valid YAML", ("weight: -2000}\n", "weight: -2000\n"), ["not valid YAML", "line"]),
    ("field is not a number", (CPG2_LINE, CPG2_LINE.replace("b: 20", "b: twenty")), ["neuron 'CPG2'", "field 'b'", "number"]),
]


def write_case(tmp_path, edit):
    old, new = edit
    assert old in GOOD, old  # the edit must really change the file
    path = tmp_path / "net.yaml"
    path.write_text(GOOD.replace(old, new, 1))
    return path


#: The Python entries of the simulators `cpg simulate` and the GA use (named in the guard's message).
SIMULATOR_ENTRIES = [(cpg.sim.stream, "stream_simulation"), (cpg.commands.simulate, "stream_simulation"),
                     (cpg.sim.kernel, "simulate_population"), (cpg.sim.kernel, "simulate")]


@pytest.fixture
def no_kernel(monkeypatch):
    """Fail loudly if anything reaches the simulator or any other compiled (numba) function.

    Every call from Python into numba code goes through a `CPUDispatcher`'s __call__, so refusing
    it there refuses every compiled function, whichever module calls it. The calls are listed too.
    """
    calls = []

    def guard(name):
        def refuse(*args, **kwargs):
            calls.append(name)
            raise AssertionError(f"the simulator ran on invalid input ({name})")
        return refuse

    def refuse_compiled(dispatcher, *args, **kwargs):
        calls.append(dispatcher.py_func.__qualname__)
        raise AssertionError(f"numba code ran on invalid input ({dispatcher.py_func.__qualname__})")

    for module, name in SIMULATOR_ENTRIES:
        monkeypatch.setattr(module, name, guard(f"{module.__name__}.{name}"))
    monkeypatch.setattr(CPUDispatcher, "__call__", refuse_compiled)
    return calls


def test_the_guard_stops_cpg_simulate_on_a_good_file(tmp_path, no_kernel):
    """Control: the guard sits where `cpg simulate` really goes, so the refusals below are checked."""
    with pytest.raises(AssertionError, match="the simulator ran"):
        main(["simulate", str(write_case(tmp_path, ("h: 0.002", "h: 0.002"))), "--duration", "1",
              "--out", str(tmp_path / "out"), "--no-record"])
    assert no_kernel and no_kernel[0].endswith("stream_simulation")


def test_the_compiled_code_guard_trips_on_any_numba_function(monkeypatch):
    """Control of the dispatcher guard alone: the streamed stepper's compiled step is refused."""
    calls = []

    def refuse_compiled(dispatcher, *args, **kwargs):
        calls.append(dispatcher.py_func.__qualname__)
        raise AssertionError("numba code ran")

    monkeypatch.setattr(CPUDispatcher, "__call__", refuse_compiled)
    with pytest.raises(AssertionError, match="numba code ran"):
        cpg.sim.stream.stream_simulation(network_from_dict(yaml.safe_load(GOOD)), 20, lambda *a: None)
    assert calls == ["_advance"]


def test_the_good_file_is_good(tmp_path):
    net = load_network(write_case(tmp_path, ("h: 0.002", "h: 0.002")))
    assert net.names == ["CPG1", "CPG2"] and net.weights()[0, 1] == -2000


@pytest.mark.parametrize("case,edit,fragments", CASES, ids=[c[0] for c in CASES])
def test_load_network_names_the_culprit(tmp_path, case, edit, fragments):
    path = write_case(tmp_path, edit)
    with pytest.raises(NetworkError) as err:
        load_network(path)
    message = str(err.value)
    assert "\n" not in message
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message


@pytest.mark.parametrize("case,edit,fragments", CASES, ids=[c[0] for c in CASES])
def test_cpg_simulate_prints_one_line_and_exits_1(tmp_path, capsys, no_kernel, case, edit, fragments):
    path = write_case(tmp_path, edit)
    code = main(["simulate", str(path), "--duration", "1", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 1
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cpg simulate: error: ")
    assert "Traceback" not in captured.err
    for fragment in fragments:
        assert fragment in lines[0]
    assert not (tmp_path / "out" / "spikes.csv").exists()
    assert no_kernel == []


@pytest.mark.parametrize("duration", ["0", "-1", "nan"])
def test_non_positive_duration_is_refused(tmp_path, capsys, no_kernel, duration):
    path = write_case(tmp_path, ("h: 0.002", "h: 0.002"))
    code = main(["simulate", str(path), "--duration", duration, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--duration: must be a finite number > 0 s" in err[0]  # usage error


def test_missing_file(tmp_path, capsys, no_kernel):
    code = main(["simulate", str(tmp_path / "nope.yaml"), "--duration", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "nope.yaml" in err[0] and "cannot read" in err[0]


def test_negative_tau_is_accepted_and_makes_g_grow():
    """Table 13's 3.5 Hz / 45 deg row prints tau < 0: dg/dt = -g/tau is applied literally (g grows)."""
    net = network_from_dict({"neurons": [
        {"name": "N", "vthresh": 0.4, "a": 10, "b": 20, "ginc": 0.015, "d": -25.94, "tau": -1.63}]})
    res = cpg.sim.kernel.simulate(net, 0.2, traces=True)
    g = res.g[0, :, 0]
    first = int(res.spikes(0)[0][0])
    assert g[first] > 0 and not res.raster[0, first + 1, 0]
    # the step after a spike: RK4 of dg/dt = g/1.63, i.e. growth by exp(h/1.63) to 1e-12
    assert g[first + 1] / g[first] == pytest.approx(math.exp(0.002 / 1.63), rel=1e-12)
