"""A network streamed in chunks (`cpg.sim.stream`) gives the kernel's spikes, v and g bit for bit."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from cpg.sim.stream import stream_simulation
from cpg.model.network import Connection, Network, NetworkError, Neuron
from cpg.sim.kernel import simulate


def random_network(rng: np.random.Generator, order: str, integrator: str) -> Network:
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


def streamed(net: Network, n_steps: int, chunk: int):
    parts = []
    stream_simulation(net, n_steps, lambda k0, r, v, g: parts.append((k0, r.copy(), v.copy(), g.copy())),
                      traces=True, chunk_steps=chunk)
    assert [p[0] for p in parts] == list(range(0, n_steps, chunk))
    return tuple(np.concatenate([p[i] for p in parts]) for i in (1, 2, 3))


@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("integrator", ["split", "joint"])
def test_chunks_reproduce_the_kernel_bit_for_bit(order, integrator):
    rng = np.random.default_rng(zlib.crc32(f"{order}/{integrator}".encode()))
    for _ in range(6):
        net = random_network(rng, order, integrator)
        ref = simulate(net, n_steps=1500, traces=True)
        assert ref.raster[0].any(), "the random networks are meant to spike"
        for chunk in (1500, 97, 1):
            raster, v, g = streamed(net, 1500, chunk)
            np.testing.assert_array_equal(raster, ref.raster[0])
            assert np.array_equal(v, ref.v[0]) and np.array_equal(g, ref.g[0])


def test_divergence_is_reported_with_the_global_step():
    # h (b + ginc) = 2.002 passes the static RK4 check, but g accumulates over spikes (tau = 100 s)
    # until h (b + g) is far beyond 2.785 and v blows up; the step counts across chunks
    net = Network((Neuron("A", vthresh=0.1, a=1e4, b=1.0, ginc=1000.0, d=0.0, tau=100.0),), name="accumulating")
    ref_step = None
    try:
        simulate(net, n_steps=5000)
    except NetworkError as exc:
        ref_step = str(exc).split(" at step ")[1].split()[0]
    assert ref_step is not None
    with pytest.raises(NetworkError, match=rf"A diverged at step {ref_step} "):
        stream_simulation(net, 5000, lambda *a: None, chunk_steps=7)
