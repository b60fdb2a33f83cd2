"""The batched numba kernel the GA runs on: populations of IFA / IFA2 networks, members in parallel.

The model (thesis sections 7.3 and 9.2; written once in `cpg.sim.equations`, docs/model.md), for
neuron i:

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

How it is fast (docs/simulator.md): members are the lanes of SIMD vectors (up to
`MAX_LANES` per worker thread, one worker per thread); a lane whose member stops takes
the next member; neurons identical in every member (stage 2's half-centre) are
simulated once and read by all lanes. The floating-point operations per neuron and
step are exactly the oracle's (no fast-math, no FMA contraction), so results are
bit-identical to the plain-Python reference (cpg/sim/reference.py).

Why one module of about 880 lines (issue 25): the compiled lane loop (`_simulate_members` and the
helpers numba inlines into it) and the Python side that launches it (the population checks, the
call plan, the shared neurons, `simulate` / `simulate_population`) share one private layout:
parameters as ``[column, neuron, lane]``, lanes compacted in place as members stop, a `Watch` as
its sequence and capture tables. Each half assumes the other's layout; split, that contract would
be spread over two files. The model's arithmetic is not here: it is `cpg.sim.equations`.
"""

from __future__ import annotations

import math
import os
from collections import OrderedDict
from dataclasses import dataclass
from typing import Sequence

import numba as nb
import numpy as np

from cpg.model.network import (
    COL_A, COL_B, COL_C, COL_D, COL_GINC, COL_T_RESET, COL_TAU, COL_VTHRESH, DEFAULT_H, GAUSS_SEIDEL, INTEGRATOR_CODES,
    INTEGRATORS, ORDER_CODES, ORDERS, PARAM_FIELDS, SPLIT, Network, NetworkError,
)
from cpg.sim import equations

N_PARAMS = len(PARAM_FIELDS)

# OpenMP's idle workers sleep instead of spinning (unless the user chose otherwise; read when numba first
# starts its thread pool, after this import). On cores shared with other jobs a spinning worker holds a core
# the descheduled one needs, and each call's barrier waits for it: on this 2-core machine at load 5 the
# 2-thread kernel ran the stage-2 workload at 12-18k evaluations/s spinning and 40-42k sleeping.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def steps_for(duration: float, h: float) -> int:
    """Number of steps of a run from 0 to `duration` inclusive: floor(T/h) + 1.

    The tiny tolerance absorbs the rounding of T/h: 0.086 / 0.002 evaluates to 42.99999999999999,
    which plain floor would count as 42 whole steps; with the tolerance it is 43 (44 steps in all).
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

    raster: np.ndarray | None  # uint8 (P, S, n); None if the caller asked for the watch's answers only (spikes=False)
    steps_run: np.ndarray  # int64 (P,): steps actually simulated (S unless stopped early)
    sequence_steps: np.ndarray  # int64 (P, len(sequence)), -1 = not reached
    capture_steps: np.ndarray  # int64 (P, len(captures)), -1 = not seen
    diverged: np.ndarray  # int64 (P, 2): (step, neuron) where v or g stopped being finite, else -1
    v: np.ndarray | None = None  # float64 (P, S, n) membrane potential after each step
    g: np.ndarray | None = None  # float64 (P, S, n) adaptation after each step
    h: float = DEFAULT_H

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
                + (f" (member {p})" if self.diverged.shape[0] > 1 else "")
            )

    def spikes(self, member: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(step, neuron) index arrays of one member's spikes, in time then neuron order."""
        if self.raster is None:
            raise ValueError("this run kept no spikes (simulate_population(..., spikes=False))")
        steps, neurons = np.nonzero(self.raster[member])
        return steps.astype(np.int64), neurons.astype(np.int64)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _fire_and_store(i, lane, v1, g1, h, par, v, g, t_fire, fired, now, event):
    """Store one lane's step after RK4: threshold, reset, IFA2's t_reset rule; True if it fired or diverged.

    ``event[lane]``: 0 = nothing, 1 = fired, 2 or 3 = v or g is no longer finite.
    """
    ok = math.isfinite(v1) and math.isfinite(g1)
    v1, g1, tf, spk = equations.fire(v1, g1, t_fire[i, lane], h, par[COL_VTHRESH, i, lane], par[COL_C, i, lane],
                                     par[COL_GINC, i, lane], par[COL_T_RESET, i, lane], 0.0)
    v[i, lane] = v1
    g[i, lane] = g1
    t_fire[i, lane] = tf
    fired[now, i, lane] = spk
    event[lane] = spk + 2 * (not ok)
    return spk or not ok


@nb.njit(cache=True, inline="always", error_model="numpy")
def _rk4_lanes(split, i, active, inp, par, v, g, h, half, sixth):
    """RK4 (`equations.rk4_step`) of neuron i in lanes 0 .. active-1, in place: v and g before threshold and reset.

    One loop of nothing but RK4, called with a literal ``split``: the lane loop holds one integrator's
    instructions only, and is short enough that the CPU overlaps several iterations' division chains.
    """
    for lane in range(active):
        x = equations.input_current(inp[lane], 0.0)  # no external current in the GA's open-loop runs
        v1, g1 = equations.rk4_step(split, v[i, lane], g[i, lane], par[COL_A, i, lane], par[COL_B, i, lane],
                                    par[COL_D, i, lane], par[COL_TAU, i, lane], x, h, half, sixth, 2.0)
        v[i, lane] = v1
        g[i, lane] = g1


#: Fewest lanes for which LLVM's vectorised lane loop (4 float64 x unroll) kicks in;
#: below it the loop runs scalar (measured: 13 ns per lane-step at 20 lanes, 4.5 ns at 24).
MIN_VECTOR_LANES = 24
#: Most lanes per worker: members run side by side as the lanes of SIMD vectors, and a
#: lane whose member has finished (early exit, divergence, end of run) takes the next
#: one. Wide is better: each lane loop pays a fixed entry cost (LLVM's run-time overlap
#: checks between the state arrays), so the stage-2 workload ran at 71k evaluations/s
#: per thread with 32 lanes, 84k with 64 and 86k with 100.
MAX_LANES = 128


@nb.njit(cache=True, inline="always", error_model="numpy")
def _load_lane(lane, p, params, weights, sources, n_sources, par, w_in, v, g, t_fire, fired, prev, q, caps_left, n_caps):
    """Put member p into a lane: its parameters, incoming weights and a fresh state (all 0)."""
    n = params.shape[1]
    for i in range(n):
        for f in range(par.shape[0]):
            par[f, i, lane] = params[p, i, f]
        for s_ in range(n_sources[i]):
            w_in[i, s_, lane] = weights[p, sources[i, s_], i]
        v[i, lane] = 0.0
        g[i, lane] = 0.0
        t_fire[i, lane] = 0.0
        fired[prev, i, lane] = False
    q[lane] = 0
    caps_left[lane] = n_caps


@nb.njit(cache=True, inline="always", error_model="numpy")
def _copy_shared_events(p, steps_run, diverged, forced_spikes, seq, shared_seq, raster, seq_steps):
    """Write the shared neurons' spikes (if a raster is kept) and sequence events into member p, up to where it stopped."""
    last = steps_run[p] - 1
    upto = diverged[p, 1] if diverged[p, 0] == last else 1 << 62  # neurons updated in the last step: all unless it diverged
    for s_ in range(forced_spikes.shape[0] if raster.shape[0] > 0 else 0):
        k = forced_spikes[s_, 0]
        if k > last:
            break
        if k < last or forced_spikes[s_, 1] < upto:
            raster[p, k, forced_spikes[s_, 1]] = 1
    for j in range(seq.shape[0]):
        k = shared_seq[j]
        if k >= 0 and (k < last or (k == last and seq[j] < upto)):
            seq_steps[p, j] = k


@nb.njit(cache=True, inline="always", error_model="numpy")
def _compact_lanes(active, par, w_in, v, g, t_fire, fired, prev, q, caps_left, member, step, lane_end, alive):
    """Move the occupied lanes (member >= 0) to the front, in order; returns how many there are.

    Without this, a worker whose members have all been handed out keeps computing finished
    lanes until its longest member ends (stage 2: 1784 steps for a mean of 1383).
    """
    dst = 0
    for src in range(active):
        if member[src] < 0:
            continue
        if src != dst:
            for i in range(v.shape[0]):
                for f in range(par.shape[0]):
                    par[f, i, dst] = par[f, i, src]
                for s_ in range(w_in.shape[1]):
                    w_in[i, s_, dst] = w_in[i, s_, src]
                v[i, dst] = v[i, src]
                g[i, dst] = g[i, src]
                t_fire[i, dst] = t_fire[i, src]
                fired[prev, i, dst] = fired[prev, i, src]
            q[dst] = q[src]
            caps_left[dst] = caps_left[src]
            member[dst] = member[src]
            step[dst] = step[src]
            lane_end[dst] = lane_end[src]
            alive[dst] = alive[src]
        dst += 1
    return dst


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _simulate_members(
    width, first, last, params, weights, n_steps, h, order, integrator, record,
    seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
    shared, shared_q, shared_seq, forced_spikes,
    raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged,
):  # pragma: no cover - compiled
    """Members first .. last-1 on `width` lanes, each lane at its own step.

    The integration of all lanes is one branch-free loop that LLVM vectorises (the
    operations per lane are exactly the oracle's, so results are bit-identical);
    spikes, divergence and the watch are handled afterwards, lane by lane. Once no member
    is left to load, finished lanes are compacted away, so the loops run over occupied
    lanes only. `width` arrives at run time on purpose: with a constant trip count LLVM
    unrolls the lane loops instead of vectorising them.

    ``shared`` = (shared_q_mode, end_all, k_stop_q, forced_div_step, forced_div_neuron).
    In shared-q mode every sequence neuron is a shared (forced) one, so q at each
    (step, neuron) is the same for all members (``shared_q``) and the shared neurons'
    spikes need no per-member work until the member is finished.
    """
    n = params.shape[1]
    m = seq.shape[0]
    n_caps = caps.shape[0]
    shared_q_mode = shared[0] != 0
    end_all = shared[1]
    k_stop_q = shared[2]
    forced_div_step = shared[3]
    forced_div_neuron = shared[4]
    half = 0.5 * h
    sixth = h / 6.0
    split = integrator == SPLIT
    par = np.zeros((params.shape[2], n, width))  # [field, neuron, lane]: lane loops read contiguous memory
    w_in = np.zeros((n, sources.shape[1], width))
    v = np.zeros((n, width))
    g = np.zeros((n, width))
    t_fire = np.zeros((n, width))
    # fired[now]: this step's spikes, fired[1 - now]: the previous step's (a parity index, not swapped
    # arrays: swapping costs two reference-count updates per step)
    fired = np.zeros((2, n, width), dtype=np.bool_)
    now = 0
    event = np.zeros((width + 7) >> 3 << 3, dtype=np.uint8)
    event_words = event.view(np.uint64)  # the event loop skips eight quiet lanes per test
    inp = np.empty(width)
    q = np.zeros(width, dtype=np.int64)
    caps_left = np.zeros(width, dtype=np.int64)
    member = np.full(width, -1, dtype=np.int64)  # -1 = idle lane (compacted away at the end of the step)
    step = np.zeros(width, dtype=np.int64)
    lane_end = np.full(width, n_steps, dtype=np.int64)  # step count at which the lane's member stops
    alive = np.zeros(width, dtype=np.bool_)  # occupied and not diverged
    done = np.zeros(width, dtype=np.bool_)  # member finished in this step (watch answered, diverged)
    next_member = first
    for lane in range(width):
        if next_member < last:
            _load_lane(lane, next_member, params, weights, sources, n_sources, par, w_in, v, g, t_fire, fired, 1 - now, q, caps_left, n_caps)
            member[lane] = next_member
            alive[lane] = True
            lane_end[lane] = end_all
            next_member += 1
    active = next_member - first  # lanes 0 .. active-1 hold a member; idle lanes are compacted away
    lockstep = True  # every lane is at the same step (the usual case: the whole population fits the lanes)
    while active > 0:
        for i in range(n):
            if forced[i]:
                # a shared neuron: its spikes are read from forced_raster where needed
                if i == forced_div_neuron:
                    # the shared run of this neuron diverged: so does every member reaching that step
                    for lane in range(active):
                        if alive[lane] and step[lane] == forced_div_step:
                            p = member[lane]
                            diverged[p, 0] = step[lane]
                            diverged[p, 1] = i
                            steps_run[p] = step[lane] + 1
                            alive[lane] = False
                            done[lane] = True
                if record:
                    for lane in range(active):
                        if alive[lane]:
                            v_out[member[lane], step[lane], i] = forced_v[step[lane], i]
                            g_out[member[lane], step[lane], i] = forced_g[step[lane], i]
                if shared_q_mode:
                    continue  # their spikes reach a member's results when it is finished
                events = False
                for lane in range(active):
                    e = forced_raster[step[lane], i]
                    event[lane] = e
                    events |= e != 0
            else:
                # coupling input, summed in ascending source order from 0.0 (as the oracle does)
                for lane in range(active):
                    inp[lane] = 0.0
                for s_ in range(n_sources[i]):
                    j = sources[i, s_]
                    this_step = order == GAUSS_SEIDEL and j < i
                    if forced[j]:
                        lag = 0 if this_step else 1
                        if lockstep:
                            kj = step[0] - lag
                            if kj >= 0 and forced_raster[kj, j] != 0:
                                for lane in range(active):
                                    inp[lane] += w_in[i, s_, lane]
                        else:
                            for lane in range(active):
                                kj = step[lane] - lag
                                if kj >= 0 and forced_raster[kj, j] != 0:
                                    inp[lane] += w_in[i, s_, lane]
                    else:
                        src = now if this_step else 1 - now
                        for lane in range(active):
                            if fired[src, j, lane]:
                                inp[lane] += w_in[i, s_, lane]
                # RK4 of every lane, then threshold, reset and IFA2's t_reset rule, in two lane loops (the
                # oracle's operations in its order; split apart, more RK4 iterations fit the CPU's window)
                if split:
                    _rk4_lanes(True, i, active, inp, par, v, g, h, half, sixth)
                else:
                    _rk4_lanes(False, i, active, inp, par, v, g, h, half, sixth)
                events = False
                for lane in range(active):
                    events |= _fire_and_store(i, lane, v[i, lane], g[i, lane], h, par, v, g, t_fire, fired, now, event)
                if record:
                    for lane in range(active):
                        if alive[lane] and event[lane] < 2:
                            v_out[member[lane], step[lane], i] = v[i, lane]
                            g_out[member[lane], step[lane], i] = g[i, lane]
            if not events:
                continue
            # spikes and divergences, lane by lane (written out here: a helper's call would update the reference
            # counts of every array it takes, at every spike)
            for word in range((active + 7) >> 3):
                if event_words[word] == 0:
                    continue  # eight lanes without a spike or a divergence
                for lane in range(word << 3, min((word + 1) << 3, active)):
                    e = event[lane]
                    if e == 0 or not alive[lane]:
                        continue
                    p = member[lane]
                    if e >= 2:
                        # RK4 went unstable (h*(b+g) beyond ~2.79) or overflowed: the member stops here
                        diverged[p, 0] = step[lane]
                        diverged[p, 1] = i
                        steps_run[p] = step[lane] + 1
                        alive[lane] = False
                        done[lane] = True
                    elif shared_q_mode:
                        # q is member-independent (read from ``shared_q``): the stop step follows directly
                        k = step[lane]
                        if raster.shape[0] > 0:
                            raster[p, k, i] = 1
                        if caps_left[lane] > 0:
                            qb = shared_q[k, i]
                            for c in range(n_caps):
                                if cap_steps[p, c] < 0 and caps[c, 0] == i and caps[c, 1] <= qb and qb <= caps[c, 2]:
                                    cap_steps[p, c] = k
                                    caps_left[lane] -= 1
                                    if caps_left[lane] == 0 and k_stop_q >= 0:
                                        lane_end[lane] = min(end_all, max(k, k_stop_q) + 1)
                    else:
                        # raster entry and `Watch` bookkeeping (captures see q before it moves); the lane is done
                        # once the watch has its answer, and still finishes this step
                        k = step[lane]
                        if raster.shape[0] > 0:
                            raster[p, k, i] = 1
                        qb = q[lane]
                        for c in range(n_caps):
                            if cap_steps[p, c] < 0 and caps[c, 0] == i and caps[c, 1] <= qb and qb <= caps[c, 2]:
                                cap_steps[p, c] = k
                                caps_left[lane] -= 1
                        if qb < m and seq[qb] == i:
                            seq_steps[p, qb] = k
                            qb += 1
                            q[lane] = qb
                        if (m > 0 and qb >= m) or (n_caps > 0 and caps_left[lane] == 0 and qb >= stop_q):
                            done[lane] = True
        now = 1 - now  # every simulated neuron's row is rewritten before it is read
        finished = False
        for lane in range(active):
            k = step[lane] + 1
            step[lane] = k
            end = done[lane] or k == lane_end[lane]
            done[lane] = end
            finished |= end
        if not finished:
            continue
        emptied = False
        for lane in range(active):
            if not done[lane]:
                continue
            done[lane] = False
            p = member[lane]
            if alive[lane]:
                steps_run[p] = step[lane]
            step[lane] = 0
            lane_end[lane] = n_steps
            if shared_q_mode:
                _copy_shared_events(p, steps_run, diverged, forced_spikes, seq, shared_seq, raster, seq_steps)
            # the lane's member is done: take the next one, or go idle
            if next_member < last:
                _load_lane(lane, next_member, params, weights, sources, n_sources, par, w_in, v, g, t_fire, fired, 1 - now, q, caps_left, n_caps)
                member[lane] = next_member
                alive[lane] = True
                lane_end[lane] = end_all
                next_member += 1
            else:
                member[lane] = -1
                alive[lane] = False
                emptied = True
        if emptied:
            active = _compact_lanes(active, par, w_in, v, g, t_fire, fired, 1 - now, q, caps_left, member, step, lane_end, alive)
        lockstep = True
        for lane in range(1, active):
            lockstep &= step[lane] == step[0]


@nb.njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def _kernel_parallel(
    params, weights, n_steps, h, order, integrator, record,
    seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
    shared, shared_q, shared_seq, forced_spikes,
    raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged, width, n_workers,
):  # pragma: no cover - compiled
    n_members = params.shape[0]
    for w in nb.prange(n_workers):
        _simulate_members(
            width, w * n_members // n_workers, (w + 1) * n_members // n_workers,
            params, weights, n_steps, h, order, integrator, record,
            seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
            shared, shared_q, shared_seq, forced_spikes,
            raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged,
        )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _kernel_serial(
    params, weights, n_steps, h, order, integrator, record,
    seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
    shared, shared_q, shared_seq, forced_spikes,
    raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged, width, n_workers,
):  # pragma: no cover - compiled
    first = np.int64(0)  # not the literal 0: that would compile a second _simulate_members (~15 s from clean)
    _simulate_members(
        width, first, params.shape[0], params, weights, n_steps, h, order, integrator, record,
        seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
        shared, shared_q, shared_seq, forced_spikes,
        raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged,
    )


@nb.njit(cache=True, error_model="numpy")
def _shared_q_table(forced_raster, seq, stop_q):  # pragma: no cover - compiled
    """q before each (step, neuron) when only shared neurons drive the sequence.

    Returns (q table (S, n), sequence steps (m,), step count at which q reaches m
    (every member stops there), first step whose end has q >= stop_q or -1).
    """
    n_steps, n = forced_raster.shape
    m = seq.shape[0]
    table = np.zeros((n_steps, n), dtype=np.int64)
    seq_at = np.full(m, -1, dtype=np.int64)
    q = 0
    end_all = n_steps
    k_stop_q = -1
    for k in range(n_steps):
        for i in range(n):
            table[k, i] = q
            if forced_raster[k, i] != 0 and q < m and seq[q] == i:
                seq_at[q] = k
                q += 1
        if k_stop_q < 0 and q >= stop_q:
            k_stop_q = k
        if m > 0 and q >= m and end_all == n_steps:
            end_all = k + 1
    return table, seq_at, end_all, k_stop_q


def _schedule(members: int) -> tuple[int, int]:
    """(lanes per worker, workers): one worker per thread, unless the population is too small to share."""
    threads = nb.get_num_threads()
    workers = max(1, min(threads, members // MIN_VECTOR_LANES))
    return min(MAX_LANES, -(-members // workers)), workers


@nb.njit(cache=True, error_model="numpy")
def _scan_population(params, weights):  # pragma: no cover - compiled
    """One pass over a population: (valid, same, linked).

    valid: every field finite (t_reset may be +inf), tau != 0, every weight finite, no self-link;
    same[i]: neuron i's parameters and incoming weights are those of member 0 in every member;
    linked[j, i]: some member has a link j -> i.
    """
    P, n, n_fields = params.shape
    valid = True
    same = np.ones(n, dtype=np.bool_)
    linked = np.zeros((n, n), dtype=np.bool_)
    for p in range(P):
        for i in range(n):
            for f in range(n_fields):
                x = params[p, i, f]
                if f == COL_T_RESET:
                    valid &= not math.isnan(x)
                else:
                    valid &= math.isfinite(x)
                same[i] &= x == params[0, i, f]
            valid &= params[p, i, COL_TAU] != 0.0
            for j in range(n):
                w = weights[p, j, i]
                valid &= math.isfinite(w)
                if w != 0.0:
                    linked[j, i] = True
                    valid &= j != i
                same[i] &= w == weights[0, j, i]
    return valid, same, linked


def _invariant_neurons(same: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """Neurons whose whole causal past is the same in every member (simulated once, shared).

    A neuron qualifies if its parameters and incoming weights are equal across the
    population (``same``) and every neuron that can reach it (``sources[j, i]``: j -> i)
    does too. In the GA's stage 2, CPG1 and CPG2 are fixed and only CPG3 varies: two
    thirds of the work disappear.
    """
    same = same.copy()
    changed = True
    while changed:
        changed = False
        for i in range(len(same)):
            if same[i] and not same[sources[:, i]].all():
                same[i] = False
                changed = True
    return same


def _check_population(params: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Raise `NetworkError` naming the first bad member and field; returns (same, linked) of `_scan_population`."""
    if params.ndim != 3 or params.shape[2] != N_PARAMS:
        raise NetworkError(f"params must have shape (members, neurons, {N_PARAMS}), got {params.shape}")
    P, n, _ = params.shape
    if weights.shape != (P, n, n):
        raise NetworkError(f"weights must have shape {(P, n, n)}, got {weights.shape}")
    if P == 0 or n == 0:
        raise NetworkError("population must have at least one member and one neuron")
    valid, same, linked = _scan_population(params, weights)
    if valid:
        return same, linked
    bad = ~np.isfinite(params)
    bad[:, :, COL_T_RESET] = np.isnan(params[:, :, COL_T_RESET])  # +inf t_reset is plain IFA
    if bad.any():
        p, i, c = np.argwhere(bad)[0]
        if c == COL_T_RESET:
            raise NetworkError(f"member {p}, neuron {i}: field 't_reset' is NaN (use +inf for plain IFA)")
        raise NetworkError(f"member {p}, neuron {i}: field {PARAM_FIELDS[c]!r} is not finite")
    tau_zero = params[:, :, COL_TAU] == 0
    if tau_zero.any():
        p, i = np.argwhere(tau_zero)[0]
        raise NetworkError(f"member {p}, neuron {i}: tau must not be 0")
    if not np.isfinite(weights).all():
        p, j, i = np.argwhere(~np.isfinite(weights))[0]
        raise NetworkError(f"member {p}: weight {j} -> {i} is not finite")
    p, i = np.argwhere(np.diagonal(weights, axis1=1, axis2=2) != 0)[0]
    raise NetworkError(f"member {p}: neuron {i} is linked to itself")


def simulate_population(
    params: np.ndarray,
    weights: np.ndarray,
    n_steps: int,
    *,
    h: float = DEFAULT_H,
    order: str = "gauss-seidel",
    integrator: str = "split",
    traces: bool = False,
    watch: Watch | None = None,
    share_invariant: bool = True,
    spikes: bool = True,
) -> SimResult:
    """Simulate P parameter sets of one topology in one call, members in parallel.

    params: (P, n, 8) in `PARAM_FIELDS` order (t_reset = +inf for plain IFA);
    weights: (P, n, n) with ``weights[p, source, target]``.
    ``share_invariant``: simulate neurons that are identical in every member once
    (results are bit-identical either way; off is for testing that claim).
    ``spikes=False``: keep no raster (a GA objective reads only the watch's steps; writing a
    (P, S, n) raster it never reads cost a tenth of its time).
    """
    params = np.ascontiguousarray(params, dtype=np.float64)
    weights = np.ascontiguousarray(weights, dtype=np.float64)
    same, linked = _check_population(params, weights)
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 1):
        raise NetworkError(f"n_steps must be a positive integer, got {n_steps!r}")
    if not (math.isfinite(h) and h > 0):
        raise NetworkError(f"h must be > 0 s, got {h!r}")
    if order not in ORDER_CODES:
        raise NetworkError(f"unknown order {order!r}; choose one of {', '.join(ORDERS)}")
    if integrator not in INTEGRATOR_CODES:
        raise NetworkError(f"unknown integrator {integrator!r}; choose one of {', '.join(INTEGRATORS)}")
    plan = _call_plan(same, linked, watch or Watch(()), share_invariant and params.shape[0] > 1)
    run = _SimulationSpec(int(n_steps), float(h), order, integrator, bool(traces))
    return _simulate_valid(params, weights, run, plan, bool(spikes))


@dataclass(frozen=True)
class _CallPlan:
    """What a call derives from its topology and watch, not from parameter values (the kernel only reads it)."""

    seq: np.ndarray  # int64 (m,): the watch's sequence
    caps: np.ndarray  # int64 (c, 3): its captures
    stop_q: int
    forced: np.ndarray  # bool (n,): the neurons taken from the shared run
    n_sources: np.ndarray  # int64 (n,): incoming links per neuron
    sources: np.ndarray  # int64 (n, max(1, most links)): their sources in ascending order (the summation order)
    shared_q: bool  # every sequence neuron is shared and no capture neuron is: q is member-independent


def _make_plan(linked: np.ndarray, seq: np.ndarray, caps: np.ndarray, stop_q: int, forced: np.ndarray) -> _CallPlan:
    n = linked.shape[0]
    n_sources = linked.sum(axis=0).astype(np.int64)
    sources = np.zeros((n, max(1, int(n_sources.max()))), dtype=np.int64)
    for i in range(n):
        sources[i, : n_sources[i]] = np.flatnonzero(linked[:, i])
    shared_q = bool(forced.any() and forced[seq].all() and not forced[caps[:, 0]].any())
    return _CallPlan(seq, caps, stop_q, forced, n_sources, sources, shared_q)


#: Plans of the last topologies and watches: a GA calls with the same ones every generation, and deriving
#: a plan (the shared neurons, the source lists, the watch's checks) cost ~35 us a call, 3% of a 2-thread one.
_PLANS: "OrderedDict[tuple, _CallPlan]" = OrderedDict()
_PLANS_KEPT = 16


def _call_plan(same: np.ndarray, linked: np.ndarray, watch: Watch, share: bool) -> _CallPlan:
    """The plan of a population whose `_scan_population` gave (same, linked); raises on a bad watch."""
    key = (same.tobytes(), linked.tobytes(), linked.shape[0], share, watch)
    try:
        hash(key)
    except TypeError:  # a watch built from lists: not hashable, planned every call
        key = None
    hit = _PLANS.get(key) if key is not None else None
    if hit is not None:
        _PLANS.move_to_end(key)
        return hit
    n = linked.shape[0]
    seq, caps, stop_q = watch.arrays()
    if ((seq < 0) | (seq >= n)).any() or ((caps[:, 0] < 0) | (caps[:, 0] >= n)).any():
        raise NetworkError(f"watch names a neuron index outside 0..{n - 1}")
    # a neuron's links are the same in every member where `same` holds, so `linked` stands for member 0's there
    forced = _invariant_neurons(same, linked) if share else np.zeros(n, dtype=np.bool_)
    if forced.all():
        forced[:] = False  # nothing varies: simulate everyone (the shared run would be the whole job)
    plan = _make_plan(linked, seq, caps, stop_q, forced)
    if key is not None:
        _PLANS[key] = plan
        if len(_PLANS) > _PLANS_KEPT:
            _PLANS.popitem(last=False)
    return plan


@dataclass(frozen=True)
class _SimulationSpec:
    """What a run is besides its population: steps, step size, update order, integrator, traces kept."""

    n_steps: int
    h: float
    order: str
    integrator: str
    traces: bool


@dataclass
class _SharedNeurons:
    """The one run of the neurons every member shares, laid out for the kernel ([step, neuron] of the whole network)."""

    raster: np.ndarray  # uint8 (S, n): their spikes, 0 for the other neurons
    v: np.ndarray  # (S, n) with traces, else (0, n)
    g: np.ndarray
    diverged: tuple[int, int]  # (step, neuron) where their run diverged, else (-1, -1)
    spikes: np.ndarray  # int64 (k, 2): (step, neuron) of every spike, in time then neuron order
    watch_tables: dict  # (sequence, stop_q) -> `_shared_q_table` of them

    def watch_table(self, seq: np.ndarray, stop_q: int) -> tuple:
        key = (seq.tobytes(), stop_q)
        if key not in self.watch_tables:
            self.watch_tables[key] = _shared_q_table(self.raster, seq, stop_q)
        return self.watch_tables[key]


#: The shared neurons' runs of the last calls: a GA calls the objective once per generation with
#: the same fixed neurons (stage 2's half-centre, the human controller's), so their run is reused.
_SHARED_RUNS: "OrderedDict[tuple, _SharedNeurons]" = OrderedDict()
_SHARED_RUNS_KEPT = 8


def _shared_neurons(params: np.ndarray, weights: np.ndarray, forced: np.ndarray, run: _SimulationSpec) -> _SharedNeurons:
    """The run of the ``forced`` neurons of member 0 on their own (read-only: callers copy what they need)."""
    idx = np.flatnonzero(forced)
    sub_params = np.ascontiguousarray(params[:1, idx])
    sub_weights = np.ascontiguousarray(weights[:1][:, idx][:, :, idx])
    key = (forced.tobytes(), sub_params.tobytes(), sub_weights.tobytes(), run)
    hit = _SHARED_RUNS.get(key)
    if hit is not None:
        _SHARED_RUNS.move_to_end(key)
        return hit
    n_steps, n = run.n_steps, params.shape[1]
    plan = _make_plan(sub_weights[0] != 0, np.zeros(0, dtype=np.int64), np.zeros((0, 3), dtype=np.int64), 0,
                      np.zeros(len(idx), dtype=np.bool_))
    sub = _simulate_valid(sub_params, sub_weights, run, plan, True)
    raster = np.zeros((n_steps, n), dtype=np.uint8)
    raster[:, idx] = sub.raster[0]
    v = np.zeros((n_steps, n) if run.traces else (0, n))
    g = np.zeros_like(v)
    if run.traces:
        v[:, idx] = sub.v[0]
        g[:, idx] = sub.g[0]
    diverged = (int(sub.diverged[0, 0]), int(idx[sub.diverged[0, 1]])) if sub.diverged[0, 0] >= 0 else (-1, -1)
    # C order: np.argwhere's result is Fortran-ordered, and a second layout compiles a second kernel (~30 s from clean)
    spikes = np.ascontiguousarray(np.argwhere(raster), dtype=np.int64)
    shared = _SharedNeurons(raster, v, g, diverged, spikes, {})
    _SHARED_RUNS[key] = shared
    if len(_SHARED_RUNS) > _SHARED_RUNS_KEPT:
        _SHARED_RUNS.popitem(last=False)
    return shared


def _simulate_valid(params, weights, run: _SimulationSpec, plan: _CallPlan, spikes) -> SimResult:
    """`simulate_population` on arguments already checked; ``plan.forced``: the neurons to take from a shared run."""
    P, n, _ = params.shape
    seq, caps, stop_q, forced = plan.seq, plan.caps, plan.stop_q, plan.forced
    n_steps, traces = run.n_steps, run.traces
    if forced.any():
        shared_run = _shared_neurons(params, weights, forced, run)
        forced_raster, forced_v, forced_g, forced_div = shared_run.raster, shared_run.v, shared_run.g, shared_run.diverged
    else:
        shared_run = None
        forced_raster = np.zeros((1, n), dtype=np.uint8)
        forced_v = forced_g = np.zeros((0, n))
        forced_div = (-1, -1)
    shared_q_mode = plan.shared_q
    if shared_q_mode:
        shared_q, shared_seq, end_all, k_stop_q = shared_run.watch_table(seq, stop_q)
        forced_spikes = shared_run.spikes
    else:
        shared_q, shared_seq = np.zeros((1, n), dtype=np.int64), np.zeros(0, dtype=np.int64)
        end_all, k_stop_q = n_steps, -1
        forced_spikes = np.zeros((0, 2), dtype=np.int64)
    shared = np.array([shared_q_mode, end_all, k_stop_q, *forced_div], dtype=np.int64)
    n_sources, sources = plan.n_sources, plan.sources
    raster = np.zeros((P, n_steps, n) if spikes else (0, 0, 0), dtype=np.uint8)  # empty: the kernel writes none
    shape = (P, n_steps, n) if traces else (0, 0, 0)
    v_out = np.zeros(shape)
    g_out = np.zeros(shape)
    steps_run = np.zeros(P, dtype=np.int64)
    seq_steps = np.full((P, len(seq)), -1, dtype=np.int64)
    cap_steps = np.full((P, len(caps)), -1, dtype=np.int64)
    diverged = np.full((P, 2), -1, dtype=np.int64)
    width, workers = _schedule(P)
    # a single worker needs no thread pool (waking it costs more than the work when cores are busy)
    kernel = _kernel_serial if workers == 1 else _kernel_parallel
    kernel(
        params, weights, n_steps, run.h, ORDER_CODES[run.order], INTEGRATOR_CODES[run.integrator], traces,
        seq, caps, stop_q, sources, n_sources, forced, forced_raster, forced_v, forced_g,
        shared, shared_q, shared_seq, forced_spikes,
        raster, v_out, g_out, steps_run, seq_steps, cap_steps, diverged, width, workers,
    )
    return SimResult(
        raster=raster if spikes else None,
        steps_run=steps_run,
        sequence_steps=seq_steps,
        capture_steps=cap_steps,
        diverged=diverged,
        v=v_out if traces else None,
        g=g_out if traces else None,
        h=run.h,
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
            raise NetworkError(f"duration must be a finite number > 0 s, got {duration!r}")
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
    """One classical RK4 step of dx/dt = f(t, x) (the scheme `equations.rk4_step` applies to v and g)."""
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


__all__: Sequence[str] = (
    "Watch",
    "SimResult",
    "simulate",
    "simulate_population",
    "population_arrays",
    "steps_for",
    "rk4_step",
    "rk4_solve",
)
