"""One network simulated in chunks of steps, each chunk handed on (to disk) before the next.

`cpg.sim.kernel` simulates populations and holds the whole run in memory: (steps x neurons)
bytes of raster and 16 bytes per neuron-step of traces, 18 TiB for ``h: 1e-12``. For one
network on the command line this module keeps only a chunk: the state (v, g, t_fire, last
step's spikes) carries over from chunk to chunk, so the spikes and traces are bit-identical
to the kernel's whatever the chunk size (``tests/test_sim_stream.py`` checks both integrators,
both update orders and several chunk sizes), and any duration runs in fixed memory.

The per-step operations are the kernel's (and the oracle's), in the same order: inputs
summed from 0.0 in ascending source order, then `cpg.sim.equations`' RK4 step (split or joint)
and its threshold, reset and IFA2's t_reset rule. A step whose v or g is no longer finite stops
the run with the kernel's divergence message.
"""

from __future__ import annotations

import math
from typing import Callable

import numba as nb
import numpy as np

from cpg.model.network import (
    COL_A, COL_B, COL_C, COL_D, COL_GINC, COL_T_RESET, COL_TAU, COL_VTHRESH, GAUSS_SEIDEL, INTEGRATOR_CODES,
    ORDER_CODES, SPLIT,
    Network, NetworkError,
)
from cpg.sim.equations import fire, input_current, rk4_step

#: Steps per chunk: 64 Ki steps of a 14-neuron network with traces is about 15 MB.
CHUNK_STEPS = 1 << 16


@nb.njit(cache=True, error_model="numpy")
def _advance(params, weights, h, order, integrator, v, g, t_fire, fired_prev, raster, v_out, g_out, record):
    """Run raster.shape[0] steps from the state (v, g, t_fire, fired_prev), updating it in place.

    Returns (step, neuron) of the first non-finite state in this chunk, or (-1, -1).
    """
    n = params.shape[0]
    half = 0.5 * h
    sixth = h / 6.0
    fired_now = np.zeros(n, dtype=np.bool_)
    for k in range(raster.shape[0]):
        for i in range(n):
            inp = 0.0
            for j in range(n):
                w = weights[j, i]
                if w != 0.0:
                    if order == GAUSS_SEIDEL and j < i:
                        if fired_now[j]:
                            inp += w
                    elif fired_prev[j]:
                        inp += w
            v1, g1 = rk4_step(integrator == SPLIT, v[i], g[i], params[i, COL_A], params[i, COL_B], params[i, COL_D],
                              params[i, COL_TAU], input_current(inp, 0.0), h, half, sixth, 2.0)
            if not (math.isfinite(v1) and math.isfinite(g1)):
                return k, i
            v1, g1, tf, spk = fire(v1, g1, t_fire[i], h, params[i, COL_VTHRESH], params[i, COL_C], params[i, COL_GINC],
                                   params[i, COL_T_RESET], 0.0)
            v[i] = v1
            g[i] = g1
            t_fire[i] = tf
            fired_now[i] = spk
            raster[k, i] = 1 if spk else 0
            if record:
                v_out[k, i] = v1
                g_out[k, i] = g1
        for i in range(n):
            fired_prev[i] = fired_now[i]
    return -1, -1


def chunk_bytes(n_neurons: int, traces: bool, chunk_steps: int = CHUNK_STEPS) -> int:
    """Memory one chunk holds: raster (1 byte per neuron-step) and, with traces, v and g (16)."""
    return chunk_steps * n_neurons * (17 if traces else 1)


def stream_simulation(
    net: Network,
    n_steps: int,
    on_chunk: Callable[[int, np.ndarray, np.ndarray | None, np.ndarray | None], None],
    *,
    traces: bool = False,
    chunk_steps: int = CHUNK_STEPS,
    progress: Callable[[int], None] | None = None,
) -> None:
    """Simulate `net` for `n_steps` steps; call ``on_chunk(first_step, raster, v, g)`` per chunk.

    raster is uint8 (steps, n), v and g float64 (steps, n) or None without traces; the arrays
    are reused between chunks (copy what you keep). ``progress(steps_done)`` after each chunk.
    """
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 1):
        raise NetworkError(f"n_steps must be a positive integer, got {n_steps!r}")
    if not (isinstance(chunk_steps, (int, np.integer)) and chunk_steps >= 1):
        raise ValueError(f"chunk_steps must be a positive integer, got {chunk_steps!r}")
    params = np.ascontiguousarray(net.params())
    weights = np.ascontiguousarray(net.weights())
    n = net.n
    v = np.zeros(n)
    g = np.zeros(n)
    t_fire = np.zeros(n)
    fired_prev = np.zeros(n, dtype=np.bool_)
    order = ORDER_CODES[net.order]
    integrator = INTEGRATOR_CODES[net.integrator]
    size = min(int(chunk_steps), int(n_steps))
    raster = np.zeros((size, n), dtype=np.uint8)
    v_out = np.zeros((size, n) if traces else (0, n))
    g_out = np.zeros_like(v_out)
    done = 0
    while done < n_steps:
        m = min(size, n_steps - done)
        r, vo, go = raster[:m], v_out[:m] if traces else v_out, g_out[:m] if traces else g_out
        k, i = _advance(params, weights, float(net.h), order, integrator, v, g, t_fire, fired_prev, r, vo, go, traces)
        if k >= 0:
            step = done + k
            raise NetworkError(
                f"{net.names[i]} diverged at step {step} (t = {step * net.h:.3f} s): v or g is no longer finite; "
                f"RK4 is unstable when h*(b + g) exceeds about 2.79: reduce h, b or ginc")
        on_chunk(done, r, vo if traces else None, go if traces else None)
        done += m
        if progress is not None:
            progress(done)
