"""IFA / IFA2 neurons, RK4, and the batched numba kernel the GA runs on.

The model (SPEC section 2, thesis chapter 7 and 9.2), for neuron i:

    dv/dt = a + I(t) - b v - g (v - d)        dg/dt = -g / tau
    v > vthresh  ->  v = c, g += ginc, t_fire = 0, outputs = weights (one step)
    IFA2: t_fire > t_reset  ->  g = 0

Time and steps: a run of ``n_steps`` steps performs ``n_steps`` updates; update k
(k = 0 .. n_steps-1) is labelled with time k*h, and "spike at step k" means the
neuron crossed threshold in update k. A run "from 0 to T" has ``steps_for(T, h)`` =
floor(T/h) + 1 steps, as in the thesis' ``for t = 0:h:T`` loops. t_fire is a float
that grows by repeated addition of h (as the thesis' MATLAB did), so t_reset
comparisons see the same rounding the thesis saw.

Update order. ``gauss-seidel`` (the thesis' CPGFRAMEWORK2, default): within a step the
neurons update in file order; neuron i sees the outputs that lower-numbered neurons set
in this step and the higher-numbered neurons' outputs of the previous step.
``jacobi``: every neuron sees only the previous step's outputs.

Integrators. ``split`` (thesis Figure 11, default): RK4 on v with g frozen at its
start-of-step value, then RK4 on g alone. ``joint``: classical RK4 on the pair (v, g).
The coupling input I is held constant over the step in both.

Spike output is a raster ``uint8[member, step, neuron]`` (1 = fired in that step).
An optional `Watch` is a tiny state machine evaluated in neuron order within each
step (exactly where the thesis' OSCILLATIONS/PHASES evaluate theirs): it lets an
objective stop a member as soon as its answer is fixed; the raster is 0 after the stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numba as nb
import numpy as np

from .network import INTEGRATORS, ORDERS, PARAM_FIELDS, Network, NetworkError

ORDER_CODES = {name: k for k, name in enumerate(ORDERS)}
INTEGRATOR_CODES = {name: k for k, name in enumerate(INTEGRATORS)}
N_PARAMS = len(PARAM_FIELDS)


def steps_for(duration: float, h: float) -> int:
    """Number of steps of a run from 0 to `duration` inclusive: floor(T/h) + 1.

    The tiny tolerance makes 4.0 / 0.002 count as 2000 although it rounds to 2000.0000000000002.
    """
    return int(math.floor(duration / h + 1e-9)) + 1


@dataclass(frozen=True)
class Watch:
    """Early-exit state machine over spikes.

    ``sequence``: neuron indices; state q (starting at 0) advances by one when neuron
    ``sequence[q]`` spikes, recording that step. ``captures``: (neuron, q_lo, q_hi)
    triples, each recording the first spike of ``neuron`` while q_lo <= q <= q_hi
    (checked before that spike advances q). A member stops when q reaches
    len(sequence), or earlier once q >= ``stop_q`` and every capture is set.
    """

    sequence: tuple[int, ...]
    captures: tuple[tuple[int, int, int], ...] = ()
    stop_q: int | None = None

    def arrays(self) -> tuple[np.ndarray, np.ndarray, int]:
        seq = np.asarray(self.sequence, dtype=np.int64).reshape(-1)
        caps = np.asarray(self.captures, dtype=np.int64).reshape(-1, 3)
        stop_q = len(seq) if self.stop_q is None else int(self.stop_q)
        return seq, caps, stop_q


@dataclass
class SimResult:
    """Output of `simulate_population`; arrays are indexed [member, step, neuron]."""

    raster: np.ndarray  # uint8 (P, S, n)
    steps_run: np.ndarray  # int64 (P,): steps actually simulated (S unless stopped early)
    sequence_steps: np.ndarray  # int64 (P, len(sequence)), -1 = not reached
    capture_steps: np.ndarray  # int64 (P, len(captures)), -1 = not seen
    diverged: np.ndarray  # int64 (P, 2): (step, neuron) where v or g stopped being finite, else -1
    v: np.ndarray | None = None  # float64 (P, S, n) membrane potential after each step
    g: np.ndarray | None = None  # float64 (P, S, n) adaptation after each step
    h: float = 0.002

    def check_finite(self, names: Sequence[str] | None = None) -> None:
        """Raise `NetworkError` naming the neuron and step if any member diverged."""
        bad = np.flatnonzero(self.diverged[:, 0] >= 0)
        if len(bad):
            p = bad[0]
            step, i = self.diverged[p]
            who = names[i] if names is not None else f"neuron {i}"
            raise NetworkError(
                f"{who} diverged at step {step} (t = {step * self.h:.3f} s): v or g is no longer finite; "
                f"RK4 is unstable when h*(b + g) exceeds about 2.79: reduce h, b or ginc"
                + (f" (member {p})" if self.raster.shape[0] > 1 else "")
            )

    def spikes(self, member: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(step, neuron) index arrays of one member's spikes, in time then neuron order."""
        steps, neurons = np.nonzero(self.raster[member])
        return steps.astype(np.int64), neurons.astype(np.int64)


@nb.njit(cache=True, inline="always")
def _dv(v: float, g: float, a: float, b: float, d: float, inp: float) -> float:
    return a + inp - b * v - g * (v - d)


@nb.njit(cache=True, inline="always")
def _dg(g: float, tau: float) -> float:
    return -g / tau


#: Members simulated together by one thread: their independent update chains overlap
#: in the CPU's pipeline (and SIMD lanes), which is where most of the speed comes from.
BLOCK = 8


@nb.njit(cache=True, parallel=True, nogil=True)
def _kernel(
    params, weights, n_steps, h, order, integrator, record,
    seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
    raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged,
):  # pragma: no cover - compiled
    n_members, n, _ = params.shape
    m = seq.shape[0]
    n_caps = caps.shape[0]
    half = 0.5 * h
    sixth = h / 6.0
    n_blocks = (n_members + BLOCK - 1) // BLOCK
    for blk in nb.prange(n_blocks):
        p0 = blk * BLOCK
        nb_ = min(BLOCK, n_members - p0)
        v = np.zeros((n, BLOCK))
        g = np.zeros((n, BLOCK))
        t_fire = np.zeros((n, BLOCK))
        fired_prev = np.zeros((n, BLOCK), dtype=np.bool_)
        fired_now = np.zeros((n, BLOCK), dtype=np.bool_)
        q = np.zeros(BLOCK, dtype=np.int64)
        caps_left = np.full(BLOCK, n_caps, dtype=np.int64)
        active = np.zeros(BLOCK, dtype=np.bool_)
        for b in range(nb_):
            active[b] = True
            steps_run[p0 + b] = n_steps
        n_active = nb_
        for k in range(n_steps):
            for i in range(n):
                n_src = n_sources[i]
                for b in range(nb_):
                    if not active[b]:
                        continue
                    p = p0 + b
                    if forced[i]:
                        spk = forced_raster[k, i] != 0
                        if record:
                            v_out[p, k, i] = forced_v[k, i]
                            g_out[p, k, i] = forced_g[k, i]
                    else:
                        inp = 0.0
                        for s_ in range(n_src):
                            j = sources[i, s_]
                            fj = fired_now[j, b] if (order == 0 and j < i) else fired_prev[j, b]
                            if fj:
                                inp += weights[p, j, i]
                        a = params[p, i, 1]
                        bb = params[p, i, 2]
                        d = params[p, i, 4]
                        tau = params[p, i, 5]
                        v0 = v[i, b]
                        g0 = g[i, b]
                        if integrator == 0:
                            k1 = _dv(v0, g0, a, bb, d, inp)
                            k2 = _dv(v0 + half * k1, g0, a, bb, d, inp)
                            k3 = _dv(v0 + half * k2, g0, a, bb, d, inp)
                            k4 = _dv(v0 + h * k3, g0, a, bb, d, inp)
                            l1 = _dg(g0, tau)
                            l2 = _dg(g0 + half * l1, tau)
                            l3 = _dg(g0 + half * l2, tau)
                            l4 = _dg(g0 + h * l3, tau)
                        else:
                            k1 = _dv(v0, g0, a, bb, d, inp)
                            l1 = _dg(g0, tau)
                            k2 = _dv(v0 + half * k1, g0 + half * l1, a, bb, d, inp)
                            l2 = _dg(g0 + half * l1, tau)
                            k3 = _dv(v0 + half * k2, g0 + half * l2, a, bb, d, inp)
                            l3 = _dg(g0 + half * l2, tau)
                            k4 = _dv(v0 + h * k3, g0 + h * l3, a, bb, d, inp)
                            l4 = _dg(g0 + h * l3, tau)
                        v1 = v0 + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                        g1 = g0 + sixth * (l1 + 2.0 * l2 + 2.0 * l3 + l4)
                        if not (math.isfinite(v1) and math.isfinite(g1)):
                            # RK4 went unstable (h*(b+g) beyond ~2.79) or overflowed
                            diverged[p, 0] = k
                            diverged[p, 1] = i
                            active[b] = False
                            steps_run[p] = k + 1
                            n_active -= 1
                            continue
                        tf = t_fire[i, b] + h
                        spk = v1 > params[p, i, 0]
                        if spk:
                            v1 = params[p, i, 6]
                            g1 = g1 + params[p, i, 3]
                            tf = 0.0
                        elif tf > params[p, i, 7]:
                            g1 = 0.0
                        t_fire[i, b] = tf
                        v[i, b] = v1
                        g[i, b] = g1
                        if record:
                            v_out[p, k, i] = v1
                            g_out[p, k, i] = g1
                    fired_now[i, b] = spk
                    if spk:
                        raster[p, k, i] = 1
                        qb = q[b]
                        for c in range(n_caps):
                            if cap_steps[p, c] < 0 and caps[c, 0] == i and caps[c, 1] <= qb and qb <= caps[c, 2]:
                                cap_steps[p, c] = k
                                caps_left[b] -= 1
                        if qb < m and seq[qb] == i:
                            seq_steps[p, qb] = k
                            q[b] = qb + 1
            for b in range(nb_):
                for i in range(n):
                    fired_prev[i, b] = fired_now[i, b]
                if active[b] and ((m > 0 and q[b] >= m) or (n_caps > 0 and caps_left[b] == 0 and q[b] >= stop_q)):
                    active[b] = False
                    steps_run[p0 + b] = k + 1
                    n_active -= 1
            if n_active == 0:
                break


def _invariant_neurons(params: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Neurons whose whole causal past is the same in every member (simulated once, shared).

    A neuron qualifies if its parameters and incoming weights are equal across the
    population and every neuron that can reach it does too. In the GA's stage 2, CPG1
    and CPG2 are fixed and only CPG3 varies: two thirds of the work disappear.
    """
    P, n, _ = params.shape
    if P < 2:
        return np.zeros(n, dtype=np.bool_)
    same = (params == params[:1]).all(axis=(0, 2)) & (weights == weights[:1]).all(axis=(0, 1))
    sources = weights[0] != 0  # [j, i]: j inhibits i (pattern is member-independent where it matters)
    changed = True
    while changed:
        changed = False
        for i in range(n):
            if same[i] and not same[sources[:, i]].all():
                same[i] = False
                changed = True
    return same


def _check_population(params: np.ndarray, weights: np.ndarray) -> None:
    if params.ndim != 3 or params.shape[2] != N_PARAMS:
        raise NetworkError(f"params must have shape (members, neurons, {N_PARAMS}), got {params.shape}")
    P, n, _ = params.shape
    if weights.shape != (P, n, n):
        raise NetworkError(f"weights must have shape {(P, n, n)}, got {weights.shape}")
    if P == 0 or n == 0:
        raise NetworkError("population must have at least one member and one neuron")
    finite_cols = [k for k, f in enumerate(PARAM_FIELDS) if f != "t_reset"]
    bad = ~np.isfinite(params[:, :, finite_cols])
    if bad.any():
        p, i, c = np.argwhere(bad)[0]
        raise NetworkError(f"member {p}, neuron {i}: field {PARAM_FIELDS[finite_cols[c]]!r} is not finite")
    if np.isnan(params[:, :, 7]).any():
        p, i = np.argwhere(np.isnan(params[:, :, 7]))[0]
        raise NetworkError(f"member {p}, neuron {i}: field 't_reset' is NaN (use +inf for plain IFA)")
    if (params[:, :, 5] == 0).any():
        p, i = np.argwhere(params[:, :, 5] == 0)[0]
        raise NetworkError(f"member {p}, neuron {i}: tau must not be 0")
    if not np.isfinite(weights).all():
        p, j, i = np.argwhere(~np.isfinite(weights))[0]
        raise NetworkError(f"member {p}: weight {j} -> {i} is not finite")
    if (np.einsum("pii->pi", weights) != 0).any():
        p, i = np.argwhere(np.einsum("pii->pi", weights) != 0)[0]
        raise NetworkError(f"member {p}: neuron {i} is linked to itself")


def simulate_population(
    params: np.ndarray,
    weights: np.ndarray,
    n_steps: int,
    *,
    h: float = 0.002,
    order: str = "gauss-seidel",
    integrator: str = "split",
    traces: bool = False,
    watch: Watch | None = None,
    share_invariant: bool = True,
) -> SimResult:
    """Simulate P parameter sets of one topology in one call, members in parallel.

    params: (P, n, 8) in `PARAM_FIELDS` order (t_reset = +inf for plain IFA);
    weights: (P, n, n) with ``weights[p, source, target]``.
    ``share_invariant``: simulate neurons that are identical in every member once
    (results are bit-identical either way; off is for testing that claim).
    """
    params = np.ascontiguousarray(params, dtype=np.float64)
    weights = np.ascontiguousarray(weights, dtype=np.float64)
    _check_population(params, weights)
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 1):
        raise NetworkError(f"n_steps must be a positive integer, got {n_steps!r}")
    if not (math.isfinite(h) and h > 0):
        raise NetworkError(f"h must be > 0 s, got {h!r}")
    if order not in ORDER_CODES:
        raise NetworkError(f"unknown order {order!r}; choose one of {', '.join(ORDERS)}")
    if integrator not in INTEGRATOR_CODES:
        raise NetworkError(f"unknown integrator {integrator!r}; choose one of {', '.join(INTEGRATORS)}")
    P, n, _ = params.shape
    seq, caps, stop_q = (watch or Watch(())).arrays()
    if ((seq < 0) | (seq >= n)).any() or ((caps[:, 0] < 0) | (caps[:, 0] >= n)).any():
        raise NetworkError(f"watch names a neuron index outside 0..{n - 1}")
    forced = _invariant_neurons(params, weights) if share_invariant else np.zeros(n, dtype=np.bool_)
    if forced.all():
        forced[:] = False  # nothing varies: simulate everyone (the shared run would be the whole job)
    if forced.any():
        idx = np.flatnonzero(forced)
        sub = simulate_population(
            params[:1, idx], weights[:1][:, idx][:, :, idx], n_steps,
            h=h, order=order, integrator=integrator, traces=traces, share_invariant=False,
        )
        forced_raster = np.zeros((n_steps, n), dtype=np.uint8)
        forced_raster[:, idx] = sub.raster[0]
        forced_v = np.zeros((n_steps, n))
        forced_g = np.zeros((n_steps, n))
        if traces:
            forced_v[:, idx] = sub.v[0]
            forced_g[:, idx] = sub.g[0]
    else:
        forced_raster = np.zeros((0, n), dtype=np.uint8)
        forced_v = forced_g = np.zeros((0, n))
    # incoming links of each neuron in ascending source order (the summation order)
    linked = (weights != 0).any(axis=0)
    n_sources = linked.sum(axis=0).astype(np.int64)
    sources = np.zeros((n, max(1, int(n_sources.max()))), dtype=np.int64)
    for i in range(n):
        sources[i, : n_sources[i]] = np.flatnonzero(linked[:, i])
    raster = np.zeros((P, n_steps, n), dtype=np.uint8)
    shape = (P, n_steps, n) if traces else (0, 0, 0)
    v_out = np.zeros(shape)
    g_out = np.zeros(shape)
    steps_run = np.zeros(P, dtype=np.int64)
    seq_steps = np.full((P, len(seq)), -1, dtype=np.int64)
    cap_steps = np.full((P, len(caps)), -1, dtype=np.int64)
    diverged = np.full((P, 2), -1, dtype=np.int64)
    _kernel(
        params, weights, int(n_steps), float(h), ORDER_CODES[order], INTEGRATOR_CODES[integrator], bool(traces),
        seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
        raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged,
    )
    return SimResult(
        raster=raster,
        steps_run=steps_run,
        sequence_steps=seq_steps,
        capture_steps=cap_steps,
        diverged=diverged,
        v=v_out if traces else None,
        g=g_out if traces else None,
        h=float(h),
    )


def simulate(
    net: Network,
    duration: float | None = None,
    *,
    n_steps: int | None = None,
    traces: bool = False,
    watch: Watch | None = None,
) -> SimResult:
    """Simulate one network from 0 to `duration` s (or for `n_steps` steps).

    Divergence is an error here (a single network is being inspected); population
    callers read `SimResult.diverged` and score such members themselves.
    """
    if n_steps is None:
        if duration is None:
            raise NetworkError("give a duration or a number of steps")
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise NetworkError(f"duration must be > 0 s, got {duration!r}")
        n_steps = steps_for(duration, net.h)
    result = simulate_population(
        net.params()[None], net.weights()[None], n_steps,
        h=net.h, order=net.order, integrator=net.integrator, traces=traces, watch=watch,
    )
    result.check_finite(net.names)
    return result


def population_arrays(net: Network, members: int) -> tuple[np.ndarray, np.ndarray]:
    """Copies of the network's (params, weights) for `members` members, to be edited per member."""
    return (
        np.repeat(net.params()[None], members, axis=0),
        np.repeat(net.weights()[None], members, axis=0),
    )


def rk4_step(f, t: float, x: float, h: float) -> float:
    """One classical RK4 step of dx/dt = f(t, x) (the scheme the kernel applies to v and g)."""
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_solve(f, x0: float, t_end: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Integrate dx/dt = f(t, x) from 0 to t_end with fixed step h; returns (t, x)."""
    n = steps_for(t_end, h)
    t = np.arange(n) * h
    x = np.empty(n)
    x[0] = x0
    for k in range(1, n):
        x[k] = rk4_step(f, t[k - 1], x[k - 1], h)
    return t, x


def spike_table(result: SimResult, member: int = 0) -> np.ndarray:
    """(k, 2) int array of (step, neuron) rows for one member."""
    steps, neurons = result.spikes(member)
    return np.stack([steps, neurons], axis=1)


__all__: Sequence[str] = (
    "Watch",
    "SimResult",
    "simulate",
    "simulate_population",
    "population_arrays",
    "steps_for",
    "rk4_step",
    "rk4_solve",
    "spike_table",
)
