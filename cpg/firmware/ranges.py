"""What the fixed-point core has to hold: the extremes of every quantity over a simulated run.

The fixed-point tick (firmware/core/cpg_core.c) computes, per neuron and update,
    z = h (b + g)        G = h g         hA = h (a + I)        gd = G d
    e = hA + gd - z v    v' = v + e P(z)
and per joint the spike sum s and the filter stages x, y. `measure_ranges` runs the
controller from its start-up state in float64 (`cpg.sim.equations`' neuron and filter
steps, the split integrator) and records the largest magnitude each of them reaches,
plus the longest interval between a joint's input spikes (the filter's ``lasttime``).
Scales are then chosen from these with headroom (`cpg.firmware.fixed`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numba as nb
import numpy as np

from cpg.sim.equations import TWO_PI, constant_alpha, filter_step, fire, input_current, rk4_step


@dataclass(frozen=True)
class Ranges:
    """Largest magnitudes over the run (per neuron / per joint) and the run's length."""

    steps: int
    v: np.ndarray  # |v| and |v'| before the reset
    h_input: np.ndarray  # |h (a + I)|
    gd: np.ndarray  # |G d|
    zv: np.ndarray  # |z v|
    e: np.ndarray  # |hA + gd - z v| and its partial sums
    z: np.ndarray  # z = h (b + g)
    G: np.ndarray  # G = h g (after spikes too)
    s: np.ndarray  # per joint: |spike sum|
    x: np.ndarray
    y: np.ndarray
    lasttime_steps: np.ndarray  # per joint: longest input-spike interval (updates)
    spikes: np.ndarray  # per neuron: spike count

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


@nb.njit(cache=True, error_model="numpy")
def _measure(params, w, jacobi, h, n_steps, v0, g0, tf0, out0, term_first, term_neuron, term_gain,
             fc1, fc2, A, B, x0, y0, lt0, ts0, i_ext, steps_per_tick):  # pragma: no cover - compiled
    n = params.shape[0]
    J = term_first.shape[0] - 1
    v, g, tf = v0.copy(), g0.copy(), tf0.copy()
    out = out0.copy()
    prev = out0.copy()
    x, y, lt, ts = x0.copy(), y0.copy(), lt0.copy(), ts0.copy()
    rv, rin, rgd, rzv, re, rz = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    rG = np.zeros(n)
    rs, rx, ry, rlt = np.zeros(J), np.zeros(J), np.zeros(J), np.zeros(J)
    count = np.zeros(n, dtype=np.int64)
    half, sixth = 0.5 * h, h / 6.0
    for k in range(n_steps):
        prev[:] = out
        for i in range(n):
            vth, a, b, ginc, d = params[i, 0], params[i, 1], params[i, 2], params[i, 3], params[i, 4]
            tau, c, trs = params[i, 5], params[i, 6], params[i, 7]
            inp = 0.0
            for j in range(n):
                if w[j, i] != 0.0 and (prev[j] if jacobi else out[j]):
                    inp += w[j, i]
            # the external current of the update's tick (0.0 in the open-loop run: inp + 0.0 == inp)
            current = input_current(inp, i_ext[k // steps_per_tick, i])
            vv, gg = v[i], g[i]
            hin = h * (a + current)
            gd = h * gg * d
            z = h * (b + gg)
            zv = z * vv
            rv[i] = max(rv[i], abs(vv))
            rin[i] = max(rin[i], abs(hin))
            rgd[i] = max(rgd[i], abs(gd))
            rzv[i] = max(rzv[i], abs(zv))
            re[i] = max(re[i], abs(hin + gd), abs(hin + gd - zv))
            rz[i] = max(rz[i], abs(z))
            vn, gn = rk4_step(True, vv, gg, a, b, d, tau, current, h, half, sixth, 2.0)
            rv[i] = max(rv[i], abs(vn))
            vn, gn, t, spk = fire(vn, gn, tf[i], h, vth, c, ginc, trs, 0.0)
            if spk:
                count[i] += 1
            rG[i] = max(rG[i], abs(h * gg), abs(h * gn))
            v[i], g[i], tf[i], out[i] = vn, gn, t, spk
        for jt in range(J):
            s = 0.0
            for t_ in range(term_first[jt], term_first[jt + 1]):
                s = s + term_gain[t_] * (1.0 if out[term_neuron[t_]] else 0.0)
            alpha2 = constant_alpha(h, fc2[jt], 1.0, TWO_PI)
            x[jt], y[jt], lt[jt], ts[jt] = filter_step(s, h, fc1[jt], A[jt], B[jt], alpha2, x[jt], y[jt], lt[jt], ts[jt],
                                                       0.0, 1.0, TWO_PI)
            rs[jt] = max(rs[jt], abs(s))
            rx[jt] = max(rx[jt], abs(x[jt]))
            ry[jt] = max(ry[jt], abs(y[jt]))
            rlt[jt] = max(rlt[jt], lt[jt] / h, ts[jt] / h)
    return rv, rin, rgd, rzv, re, rz, rG, rs, rx, ry, rlt, count


def term_arrays(controller) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first index per joint + end, neuron index, gain) of the readout sums, in summation order."""
    index = {name: i for i, name in enumerate(controller.network.names)}
    first, neuron, gain = [0], [], []
    for j in controller.joints:
        for name, g in j.terms:
            neuron.append(index[name])
            gain.append(float(g))
        first.append(len(neuron))
    return np.array(first, dtype=np.int64), np.array(neuron, dtype=np.int64), np.array(gain, dtype=np.float64)


def measure_ranges(controller, duration_s: float, i_ext: np.ndarray | None = None) -> Ranges:
    """Run `controller` from its start-up state for `duration_s` and record the extremes.

    `i_ext`: (ticks, neurons) external current of each servo tick (its last row repeats past its
    end); None: no external current (the open-loop run)."""
    net = controller.network
    st = controller.initial_state()
    n_steps = int(round(duration_s / net.h))
    S = controller.steps_per_tick
    ticks = -(-n_steps // S) + 1
    if i_ext is None:
        i_ext = np.zeros((ticks, net.n))
    elif i_ext.shape[0] < ticks:
        i_ext = np.concatenate([i_ext, np.repeat(i_ext[-1:], ticks - i_ext.shape[0], axis=0)])
    first, neuron, gain = term_arrays(controller)
    flt = [j.filter for j in controller.joints]
    res = _measure(
        np.ascontiguousarray(net.params()), np.ascontiguousarray(net.weights()), net.order == "jacobi", float(net.h),
        n_steps, st.v.astype(np.float64), st.g.astype(np.float64), st.t_fire.astype(np.float64),
        st.out.astype(np.bool_), first, neuron, gain,
        np.array([f.fc1 for f in flt]), np.array([f.fc2 for f in flt]), np.array([f.A for f in flt]),
        np.array([f.B for f in flt]), st.x.astype(np.float64), st.y.astype(np.float64),
        st.lasttime.astype(np.float64), st.tspike.astype(np.float64),
        np.ascontiguousarray(i_ext, dtype=np.float64), S,
    )
    rv, rin, rgd, rzv, re, rz, rG, rs, rx, ry, rlt, count = res
    return Ranges(n_steps, rv, rin, rgd, rzv, re, rz, rG, rs, rx, ry, np.ceil(rlt).astype(np.int64), count)


# --- controllers with sensor inputs: the range run fed a sensor trace ----------------------------------------------

def trace_currents(controller, trace: Sequence[Mapping[str, Any] | None]) -> np.ndarray:
    """(ticks, neurons) external current of each tick when `controller` is ticked with the samples of
    `trace` (as ``inst.tick(sample)`` takes them, its sensor delay included): the float64 backend's
    own input term (`cpg.model.inputs.input_currents`), so the range run hears what the core hears."""
    from cpg.sim.backends import make_instance

    inst = make_instance(controller, backend="numba")
    out = np.zeros((len(trace), controller.network.n))
    for k, sample in enumerate(trace):
        inst.tick(sample)
        out[k] = inst.i_ext
    return out


def combined(a: Ranges, b: Ranges) -> Ranges:
    """The extremes of two runs (steps and spike counts: the first's)."""
    fields = {k: (np.maximum(getattr(a, k), getattr(b, k)) if k not in ("steps", "spikes") else getattr(a, k))
              for k in a.__dict__}
    return Ranges(**fields)
