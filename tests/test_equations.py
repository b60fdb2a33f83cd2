"""The model's equations in one module (`cpg.sim.equations`): every engine gives the bits it gave before.

`engine_runs()` runs each engine that integrates the neuron equations (the batched kernel, the
numba controller backend in float64 and float32, the streaming simulator, the fixed-point range
analysis, the stepped-input demo, the filter) on fixed inputs and condenses each output to exact
values (spike lists, float hex strings, SHA-256 digests of whole arrays). The fixture
tests/data/equations/engine_runs.json holds what the code gave before the equations moved into one
module (recorded at commit 4a20b63 with ``python tests/test_equations.py --record``); the tests
compare today's engines against it key by key. The engines' agreement with the plain-Python
oracle (cpg/sim/reference.py) is tested where it always was (test_kernel_vs_oracle.py,
test_controller.py, test_sim_stream.py). The inputs do not depend on those files: the random networks'
generators are frozen copies, and the controllers are data (tests/data/equations/controllers.json).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
FIXTURE = ROOT / "tests" / "data" / "equations" / "engine_runs.json"
#: the controllers the stepper and range runs use, as data (drawn once by test_controller's generators; kept
#: as data so that a change of a generator or of a file check elsewhere cannot move the inputs)
CONTROLLERS = ROOT / "tests" / "data" / "equations" / "controllers.json"
THESIS = ROOT / "data" / "thesis"
FIELDS = ("vthresh", "a", "b", "ginc", "d", "tau")


def fixture_controllers() -> list:
    """(name, Controller) of CONTROLLERS, built directly (no file checks: some draws have a negative filter B,
    which controller files now refuse, but the equations take)."""
    from cpg.model.controller import Controller, JointReadout
    from cpg.model.network import network_from_dict
    from cpg.model.readout import FilterParams

    out = []
    for name, d in json.loads(CONTROLLERS.read_text()).items():
        net = network_from_dict(d["network"], f"{CONTROLLERS}: {name}")
        joints = tuple(
            JointReadout(j["name"], tuple((n, float(g)) for n, g in j["terms"].items()), FilterParams(**j["filter"]),
                         tuple(j["range_deg"]), j["scale"]["positive"], j["scale"]["negative"], tuple(j["limits_deg"]))
            for j in d["readout"]["joints"])
        assert d["startup"] == {"policy": "cold"}
        out.append((name, Controller(net, joints, d["servo_tick_s"], "cold", None, d["name"])))
    return out


def random_population_network(rng: np.random.Generator):
    """2-12 neurons over the magnitudes of tables 12-14 (test_kernel_vs_oracle's generator, frozen here)."""
    import pandas as pd

    rows = np.vstack([pd.read_csv(THESIS / name)[list(FIELDS)].to_numpy(float) for name in (
        "table12_stage1_frequency.csv", "table13_stage2_phase.csv", "table14_stage2_phase_I23x1000.csv")])
    n = int(rng.integers(2, 13))
    neurons = []
    for _ in range(n):
        base = rows[rng.integers(len(rows))] * rng.uniform(0.2, 5.0, size=6)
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
    params = np.zeros((1, n, 8))
    for i, p in enumerate(neurons):
        params[0, i] = [p["vthresh"], p["a"], p["b"], p["ginc"], p["d"], p["tau"], p["c"],
                        math.inf if p["t_reset"] is None else p["t_reset"]]
    weights = np.zeros((1, n, n))
    for src, dst, w in links:
        weights[0, src, dst] += w
    return params, weights


def random_stream_network(rng: np.random.Generator, order: str, integrator: str):
    """2-5 spiking neurons with inhibitory links (test_sim_stream's generator, frozen here)."""
    from cpg.model.network import Connection, Network, Neuron

    n = int(rng.integers(2, 6))
    neurons = []
    for k in range(n):
        t_reset = None if rng.random() < 0.3 else float(rng.uniform(0.05, 0.5))
        neurons.append(Neuron(f"N{k}", vthresh=float(rng.uniform(0.1, 1.0)), a=float(rng.uniform(5, 60)),
                              b=float(rng.uniform(1, 50)), ginc=float(rng.uniform(0, 5)),
                              d=float(rng.uniform(-60, 0)), tau=float(rng.uniform(0.05, 3)),
                              c=float(rng.uniform(-0.2, 0.1)), t_reset=t_reset))
    links = [Connection(f"N{i}", f"N{j}", float(-rng.uniform(10, 5000)))
             for i in range(n) for j in range(n) if i != j and rng.random() < 0.5]
    return Network(tuple(neurons), tuple(links), order=order, integrator=integrator, name="random")


def digest(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    return f"{a.dtype.str}{a.shape}:" + hashlib.sha256(a.tobytes()).hexdigest()


def spike_list(raster: np.ndarray) -> list:
    """[count, digest of the (step, neuron) pairs] of a (steps, neurons) raster."""
    where = np.argwhere(raster).astype(np.int64)
    return [len(where), digest(where)]


def exact(a) -> list:
    """Floats as hex strings (exact, -0.0 and inf included)."""
    return [float(x).hex() for x in np.asarray(a, dtype=np.float64).ravel()]


def _kernel_runs(out: dict) -> None:
    from cpg.sim.kernel import Watch, simulate_population

    for order in ("gauss-seidel", "jacobi"):
        for integrator in ("split", "joint"):
            rng = np.random.default_rng(zlib.crc32(f"equations/{order}/{integrator}".encode()))
            for k in range(6):
                params, weights = random_population_network(rng)
                res = simulate_population(params, weights, 400, order=order, integrator=integrator, traces=True)
                out[f"kernel/{order}/{integrator}/{k}"] = {
                    "spikes": spike_list(res.raster[0]), "diverged": res.diverged.tolist(),
                    "v": digest(res.v), "g": digest(res.g), "v_last": exact(res.v[0, -1]),
                }
    # a population on two workers with shared neurons and a watch (the GA's path)
    rng = np.random.default_rng(7)
    params, weights = random_population_network(rng)
    while params.shape[1] < 4:
        params, weights = random_population_network(rng)
    P = 61
    params, weights = np.repeat(params, P, axis=0), np.repeat(weights, P, axis=0)
    last = params.shape[1] - 1
    weights[:, last, :] = 0.0
    params[1:, last, 1] *= rng.uniform(0.2, 5.0, size=P - 1)
    for integrator in ("split", "joint"):
        for traces in (False, True):
            res = simulate_population(params, weights, 500, integrator=integrator, traces=traces,
                                      watch=Watch((0, 1, 0), ((last, 0, 2),), 2))
            out[f"kernel/population/{integrator}/traces={traces}"] = {
                "raster": digest(res.raster), "steps_run": res.steps_run.tolist(),
                "sequence_steps": res.sequence_steps.tolist(), "capture_steps": res.capture_steps.tolist(),
                "diverged": res.diverged.tolist(), "v": digest(res.v) if traces else None,
                "g": digest(res.g) if traces else None,
            }


def _objective_runs(out: dict) -> None:
    import pandas as pd

    from cpg.search.objectives import STAGE1_GENES, STAGE2_GENES, oscillations, phases

    t12 = pd.read_csv(THESIS / "table12_stage1_frequency.csv")
    t13 = pd.read_csv(THESIS / "table13_stage2_phase.csv")
    osc = t12[t12.frequency_hz == 0.5][list(STAGE1_GENES)].to_numpy(float)[0]
    trial = t13[(t13.frequency_hz == 0.5) & (t13.phase_deg == 90.0)][list(STAGE2_GENES)].to_numpy(float)[0]
    rng = np.random.default_rng(2006)
    genes = np.repeat(trial[None], 60, axis=0)
    genes[1:] *= rng.uniform(0.0, 5.0, size=(59, trial.size))
    for integrator in ("split", "joint"):
        out[f"objective/phases/{integrator}"] = exact(phases(genes, osc, 0.5, 90.0, integrator=integrator).fitness)
    oscs = np.repeat(osc[None], 60, axis=0) * rng.uniform(0.5, 2.0, size=(60, osc.size))
    out["objective/oscillations"] = exact(oscillations(oscs, 0.5).fitness)


def _stepper_runs(out: dict) -> None:
    from cpg.errors import UserError

    for name, ctl in fixture_controllers():
        for dtype in ("float64", "float32"):
            inst = make_instance(ctl, "numba", dtype=dtype)
            try:
                run = inst.run(20, traces=True)
            except UserError as exc:
                out[f"stepper/{name}/{dtype}"] = {"error": str(exc)}
                continue
            st = inst.state()
            out[f"stepper/{name}/{dtype}"] = {
                "raster": digest(run.raster), "angles": digest(run.angles_deg), "commands": digest(run.commands_deg),
                "v": digest(run.v), "g": digest(run.g),
                "state": [exact(a) for a in (st.v, st.g, st.t_fire, st.x, st.y, st.lasttime, st.tspike)],
            }


def _stream_runs(out: dict) -> None:
    from cpg.sim.stream import stream_simulation

    for order in ("gauss-seidel", "jacobi"):
        for integrator in ("split", "joint"):
            rng = np.random.default_rng(zlib.crc32(f"equations/stream/{order}/{integrator}".encode()))
            for k in range(3):
                net = random_stream_network(rng, order, integrator)
                parts = []
                stream_simulation(net, 1500, lambda k0, r, v, g: parts.append((r.copy(), v.copy(), g.copy())),
                                  traces=True, chunk_steps=97)
                raster, v, g = (np.concatenate([p[i] for p in parts]) for i in range(3))
                out[f"stream/{order}/{integrator}/{k}"] = {
                    "spikes": spike_list(raster), "v": digest(v), "g": digest(g)}


def _range_runs(out: dict) -> None:
    from cpg.errors import UserError
    from cpg.firmware.ranges import measure_ranges

    for name, ctl in fixture_controllers()[:5]:
        try:
            r = measure_ranges(ctl, 3.0)
        except UserError as exc:
            out[f"ranges/{name}"] = {"error": str(exc)}
            continue
        out[f"ranges/{name}"] = {k: (exact(v) if isinstance(v, np.ndarray) else v) for k, v in r.__dict__.items()}


def _half_centre_runs(out: dict) -> None:
    from cpg.protocols.half_centre import stepped_input_run, table11_neurons

    neuron = table11_neurons(THESIS / "table11_single_neuron_demo.csv")["spike_frequency_adaptation"]
    for integrator in ("split", "joint"):
        for a_on, t_on, t_off in ((24.0, 0.5, 2.5), (30.0, 0.0, 1.0)):
            run = stepped_input_run(neuron, a_on, t_on=t_on, t_off=t_off, duration=3.0, integrator=integrator)
            out[f"half_centre/stepped/{integrator}/{a_on}"] = {
                "spikes": np.flatnonzero(run.result.raster[0, :, 0]).tolist(),
                "v": digest(run.result.v), "g": digest(run.result.g), "v_last": exact(run.result.v[0, -1])}


def _filter_runs(out: dict) -> None:
    from cpg.readout.filter import lowpass_members

    rng = np.random.default_rng(29)
    signal = (rng.random((4, 3000)) < 0.05) * rng.uniform(-2.0, 2.0, size=(4, 3000))
    y = lowpass_members(signal, 0.002, [15.0, 5.0, 30.0, 2.0], [2.0, 1.0, 0.5, 4.0], [0.0, 140.0, 30.0, 0.0],
                        [0.0, 15.0, -3.0, 8.0])
    out["filter/lowpass_members"] = {"y": digest(y), "y_last": exact(y[:, -1])}


def engine_runs() -> dict:
    out: dict = {}
    for part in (_kernel_runs, _objective_runs, _stepper_runs, _stream_runs, _range_runs, _half_centre_runs,
                 _filter_runs):
        part(out)
    return json.loads(json.dumps(out))  # the fixture's own types (tuples -> lists)


@pytest.fixture(scope="module")
def today() -> dict:
    return engine_runs()


@pytest.fixture(scope="module")
def before() -> dict:
    return json.loads(FIXTURE.read_text())


def test_every_engine_gives_the_bits_it_gave_before_the_refactor(today, before):
    assert sorted(today) == sorted(before)
    differ = [key for key in before if today[key] != before[key]]
    assert not differ, f"{len(differ)} of {len(before)} runs changed, first: {differ[:5]}"


def test_the_recorded_runs_exercise_the_equations(before):
    """The fixture is about runs that spike, reset and adapt, in every engine and both integrators."""
    kernel_spikes = [v["spikes"][0] for k, v in before.items() if k.startswith("kernel/") and "spikes" in v]
    assert sum(s > 0 for s in kernel_spikes) >= 20 and sum(kernel_spikes) > 3000
    steppers = [v for k, v in before.items() if k.startswith("stepper/")]
    assert sum("error" not in v for v in steppers) >= 12
    assert all(before[f"stream/{o}/{i}/0"]["spikes"][0] > 0 for o in ("gauss-seidel", "jacobi") for i in ("split", "joint"))
    assert all(len(v["spikes"]) > 10 for k, v in before.items() if k.startswith("half_centre/"))
    assert sum(float.fromhex(s) for s in before["ranges/hco"]["spikes"]) > 10
    assert not math.isinf(float.fromhex(before["objective/phases/split"][0]))


def _driven_pair(a0: float) -> "Controller":  # noqa: F821
    """N0 (no incoming link, tonic input a0) inhibits N1; one joint reads both."""
    from cpg.model.controller import Controller, JointReadout
    from cpg.model.network import Connection, Network, Neuron
    from cpg.model.readout import FilterParams

    net = Network((Neuron("N0", vthresh=0.4, a=a0, b=50.0, ginc=0.03, d=-25.94, tau=1.6251),
                   Neuron("N1", vthresh=0.4, a=30.0, b=50.0, ginc=0.03, d=-25.94, tau=1.6251, t_reset=0.3)),
                  (Connection("N0", "N1", -3000.0),), name="driven_pair")
    joint = JointReadout("left_hip", (("N0", 1.0), ("N1", -1.0)), FilterParams(15.0, 2.0, 140.0, 15.0),
                         (-10.0, 35.0), 0.5, 0.5, (-20.0, 40.0))
    return Controller(net, (joint,), name="driven_pair")


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_external_current_enters_the_neuron_equation_as_input(dtype):
    """The seam: an external current i_ext on a neuron without incoming links is a tonic input.

    dv/dt = a + (sum + i_ext) - ...: with no incoming link the sum is +0.0, so a + (0.0 + c) and
    (a + c) + (0.0 + 0.0) are the same number: the run with i_ext = c must equal, bit for bit, the
    run of the controller whose a is a + c (computed in the backend's float type), and differ from
    the run without it.
    """
    T = np.dtype(dtype).type
    a0, c = 24.0, 9.5
    fed = make_instance(_driven_pair(a0), "numba", dtype=dtype)
    fed.i_ext[0] = c
    with_input = fed.run(40)
    shifted = make_instance(_driven_pair(float(T(a0) + T(c))), "numba", dtype=dtype).run(40)
    plain = make_instance(_driven_pair(a0), "numba", dtype=dtype).run(40)
    np.testing.assert_array_equal(with_input.raster, shifted.raster)
    np.testing.assert_array_equal(with_input.angles_deg, shifted.angles_deg)
    assert not np.array_equal(with_input.raster, plain.raster)  # the current did reach the equation


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_reference_and_numba_add_the_external_current_the_same_way(seed, dtype):
    """The input term's order (synaptic sum, then + i_ext, then a + I) is the same in the oracle, written
    apart, and in the compiled equations: with currents on linked neurons the two backends agree bit for bit."""
    from cpg.errors import UserError

    ctl = dict(fixture_controllers())[f"random{seed}"]
    currents = np.random.default_rng(seed).uniform(-5.0, 5.0, ctl.network.n) * np.abs(
        np.array([nrn.a for nrn in ctl.network.neurons]))  # up to 5x each neuron's tonic input, either sign
    runs, states = [], []
    for backend in ("reference", "numba"):
        inst = make_instance(ctl, backend, dtype=dtype)
        inst.i_ext[:] = currents
        try:
            runs.append(inst.run(20))
        except UserError as exc:
            runs.append(str(exc))
        states.append(inst.state())
    ref, fast = runs
    if isinstance(ref, str) or isinstance(fast, str):
        assert ref == fast  # both diverge, at the same step and neuron
        return
    np.testing.assert_array_equal(ref.raster, fast.raster)
    np.testing.assert_array_equal(ref.angles_deg, fast.angles_deg)
    for field in ("v", "g", "t_fire", "x", "y"):  # the last bits too: another order of the additions moves them
        np.testing.assert_array_equal(getattr(states[0], field), getattr(states[1], field), err_msg=field)
    unfed = make_instance(ctl, "numba", dtype=dtype).run(20)
    assert not (np.array_equal(unfed.raster, fast.raster) and np.array_equal(unfed.angles_deg, fast.angles_deg))


def test_the_input_term_adds_in_the_same_order_in_the_oracle_and_the_compiled_equations():
    """I = (sum of the active weights, in source order) + i_ext, then a + I: constructed so that every other
    order of these additions gives another number, with two drivers that fire in every step."""
    from cpg.model.controller import Controller, JointReadout
    from cpg.model.network import Connection, Network, Neuron
    from cpg.model.readout import FilterParams

    w0, w1, i_ext, a = -2.76, -2.57, 1.84, 0.1
    orders = {a + ((w0 + w1) + i_ext), a + ((i_ext + w0) + w1), (a + i_ext) + (w0 + w1), (a + (w0 + w1)) + i_ext}
    assert len(orders) == 4  # the test can tell the orders apart
    driver = dict(vthresh=0.001, a=1000.0, b=1.0, ginc=0.0, d=0.0, tau=1.0)  # v = 2 after every step: fires each step
    net = Network((Neuron("D0", **driver), Neuron("D1", **driver),
                   Neuron("T", vthresh=1e6, a=a, b=50.0, ginc=0.0, d=0.0, tau=1.0)),
                  (Connection("D0", "T", w0), Connection("D1", "T", w1)), name="input_order")
    joint = JointReadout("left_hip", (("D0", 1.0),), FilterParams(15.0, 2.0), (-10.0, 35.0), 1.0, 1.0, (-20.0, 40.0))
    ctl = Controller(net, (joint,), name="input_order")
    states = []
    for backend in ("reference", "numba"):
        inst = make_instance(ctl, backend)
        inst.i_ext[2] = i_ext
        run = inst.run(2)
        assert run.raster[:, :2].all() and not run.raster[:, 2].any()  # the drivers fire in every step
        states.append(inst.state())
    assert states[0].v[2] != 0.0
    assert states[0].v[2] == states[1].v[2] and states[0].g[2] == states[1].g[2]


@pytest.mark.parametrize("backend", ["reference", "numba"])
def test_an_assigned_external_current_is_taken_in_the_instance_type_and_checked(backend):
    """A caller may assign any sequence to i_ext: it runs in the instance's float type (a float64 list into a
    float32 instance gives the float32 run), and one of the wrong length is refused in one line."""
    from cpg.errors import UserError

    fed = make_instance(_driven_pair(24.0), backend, dtype="float32")
    fed.i_ext = [9.5, 0.0]  # a plain list of Python floats
    in_place = make_instance(_driven_pair(24.0), backend, dtype="float32")
    in_place.i_ext[0] = 9.5
    a, b = fed.run(10), in_place.run(10)
    np.testing.assert_array_equal(a.raster, b.raster)
    assert a.angles_deg.dtype == np.float32 and np.array_equal(a.angles_deg, b.angles_deg)
    fed.i_ext = np.zeros(3)
    with pytest.raises(UserError, match=r"i_ext: one external current per neuron \(2\), got shape \(3,\)"):
        fed.run(1)


def test_a_zero_external_current_leaves_every_synaptic_sum_unchanged():
    """x + 0.0 is x for every x but -0.0; a synaptic sum starts at +0.0 and adds non-zero weights, so
    it is never -0.0 (also when the weights cancel exactly) and `input_current(sum, 0.0)` keeps its bits."""
    from cpg.sim.equations import input_current

    rng = np.random.default_rng(3)
    for _ in range(200):
        weights = -(10.0 ** rng.uniform(-3, 9, size=int(rng.integers(1, 6))))
        weights = np.concatenate([weights, -weights[: int(rng.integers(0, len(weights) + 1))]])  # some cancel
        total = 0.0
        for w in rng.permutation(weights):
            total += w
            assert np.signbit(total) == (total < 0)  # never -0.0
            assert float(input_current(total, 0.0)).hex() == total.hex()
    assert float(input_current(-0.0, 0.0)).hex() == "0x0.0p+0"  # the one value it would change


def test_each_engine_compiles_one_specialisation_per_float_type():
    """The equations are inlined into each engine: running several controllers and networks adds no
    second compiled version of an engine (each costs seconds in a fresh clone)."""
    import cpg.sim.stepper
    import cpg.sim.stream
    from cpg.errors import UserError
    from cpg.sim.stream import stream_simulation

    for k, (_, ctl) in enumerate(fixture_controllers()[:5]):
        for dtype in ("float64", "float32"):
            try:
                make_instance(ctl, "numba", dtype=dtype).run(3, traces=k % 2 == 0)
            except UserError:  # a random network may diverge; the compiled code ran all the same
                pass
    assert len(cpg.sim.stepper._advance.signatures) == 2, cpg.sim.stepper._advance.signatures
    rng = np.random.default_rng(5)
    for order, integrator, traces in (("gauss-seidel", "split", True), ("jacobi", "joint", False)):
        stream_simulation(random_stream_network(rng, order, integrator), 300, lambda *a: None, traces=traces, chunk_steps=97)
    assert len(cpg.sim.stream._advance.signatures) == 1, cpg.sim.stream._advance.signatures


ENGINES = ("cpg.sim.kernel", "cpg.sim.stepper", "cpg.sim.stream", "cpg.firmware.ranges", "cpg.readout.filter",
           "cpg.protocols.human.fitness")


def test_no_engine_runs_from_a_numba_cache_older_than_the_equations(today):
    """Numba's cache checks only the caller's own source file, not the equations it inlined: an engine
    compiled before cpg/sim/equations.py last changed would go on running the old equations. Each
    engine's cache index that numba would load must be younger than the equations (else: delete
    cpg's __pycache__ folders). Reads numba's cache objects (private, numba pinned in constraints.txt)."""
    import importlib

    from numba.core.registry import CPUDispatcher

    import cpg.sim.equations

    equations_mtime = Path(cpg.sim.equations.__file__).stat().st_mtime
    checked, stale = 0, []
    for name in ENGINES:
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if not isinstance(obj, CPUDispatcher) or obj._cache is None or getattr(obj, "__module__", name) != name:
                continue
            cache_file = getattr(obj._cache, "_cache_file", None)  # None: a function compiled without cache=True
            index = Path(cache_file._index_path) if cache_file is not None else None
            # an index numba would load: it exists and was written for the caller's source as it is now
            if index is not None and index.exists() and cache_file._load_index():
                checked += 1
                if index.stat().st_mtime < equations_mtime:
                    stale.append(f"{name}.{attr} ({index})")
    assert checked >= 5, "`today` compiled the engines, so their caches exist"
    assert not stale, "numba caches older than cpg/sim/equations.py (delete them): " + ", ".join(stale)


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    FIXTURE.write_text(json.dumps(engine_runs(), indent=0, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE}")
