"""The thesis' stage objectives OSCILLATIONS (frequency) and PHASES (phase), docs/model.md#parameter-search.

Both run the Figure 46 network: a half-centre CPG1 <-> CPG2 (neurons 0 and 1, sharing
one gene set, I12 = I21) and, for PHASES, CPG3 (neuron 2) inhibited by CPG2 (I23).
Every neuron is IFA2 with t_reset = 11 / (24 f). The run is 0 .. 2/f, i.e.
``steps_for(2 / f, h)`` steps, and event times are ``step * h``.

State machine (evaluated per spike, in neuron order within a step, as the thesis'
loop does): q = 0; CPG2 fires at q = 0 -> CPG2start, q = 1; CPG1 fires at q = 1 ->
CPG1start, q = 2; CPG2 fires at q = 2 -> CPG1end, stop. PHASES also records
CPG3start, CPG3's *first* spike while q is 1 or 2 (checked before that step's later
neurons move q on).

Choices where the thesis is silent:

* Unset events count as 0 s in the error terms. The thesis' MATLAB "initialises all
  variables" to 0 and never tests whether an event happened except through CPG1end's
  penalty; keeping that makes a network that never oscillates score
  ``2 (T/2)^2 + 10000`` rather than something arbitrary. The score objects report
  unset events as NaN so that nobody mistakes 0 s for a real spike.
* A member whose state stops being finite (RK4 instability, overflow) scores +inf:
  the GA treats it as the worst possible chromosome.
* ``measured_frequency_hz`` = 1 / (CPG1end - CPG2start): one full cycle, from CPG2's
  first spike to its first spike after CPG1's burst.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from cpg.model.network import COL_C, COL_T_RESET, DEFAULT_H, PARAM_FIELDS, Connection, Network, NetworkError, Neuron, t_reset_for
from cpg.sim.kernel import Watch, simulate_population, steps_for

STAGE1_GENES = ("vthresh", "a", "b", "ginc", "d", "tau", "I12")
STAGE2_GENES = ("vthresh", "a", "b", "ginc", "d", "tau", "I23")
CPG1, CPG2, CPG3 = 0, 1, 2
NAMES = ("CPG1", "CPG2", "CPG3")
#: The thesis' spike sequence CPG2, CPG1, CPG2 (start of a cycle, half-way, end).
SEQUENCE = (CPG2, CPG1, CPG2)
#: CPG3start: first CPG3 spike while q is 1 or 2.
CAPTURE = (CPG3, 1, 2)
NO_OSCILLATION_PENALTY = 10000.0  # s^2, error3 of OSCILLATIONS
EARLY_PHASE_PENALTY = 100000.0  # deg^2, error2 of PHASES


def _positive_frequency(frequency_hz: Any) -> float:
    f = float(frequency_hz)
    if not (math.isfinite(f) and f > 0):
        raise NetworkError(f"frequency must be a finite number > 0 Hz, got {frequency_hz!r}")
    return f


def gene_array(genes: Any, names: Sequence[str], what: str, error: type[Exception] = NetworkError) -> np.ndarray:
    """(P, len(names)) float64 copy of a gene array (a single chromosome becomes P = 1); bad shape or non-finite genes raise `error`."""
    arr = np.array(genes, dtype=np.float64, ndmin=2)
    if arr.ndim != 2 or arr.shape[1] != len(names) or arr.shape[0] == 0:
        raise error(f"{what}: expected shape (members, {len(names)}) with genes {', '.join(names)}, got {np.shape(genes)}")
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        p, k = bad[0]
        raise error(f"{what}: member {p}, gene {names[k]!r} is not finite ({arr[p, k]!r})")
    return arr


def _neuron_rows(genes6: np.ndarray, t_reset: float) -> np.ndarray:
    """(P, 8) parameter rows in PARAM_FIELDS order from (P, 6) neuron genes; c = 0."""
    rows = np.empty((genes6.shape[0], len(PARAM_FIELDS)))
    rows[:, :COL_C] = genes6  # the genes are the fields before c, in PARAM_FIELDS order
    rows[:, COL_C] = 0.0
    rows[:, COL_T_RESET] = t_reset
    return rows


def stage1_arrays(genes: Any, frequency_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(params (P, 2, 8), weights (P, 2, 2)) of the OSCILLATIONS half-centre."""
    g = gene_array(genes, STAGE1_GENES, "stage-1 genes")
    rows = _neuron_rows(g[:, :6], t_reset_for(frequency_hz))
    params = np.stack([rows, rows], axis=1)
    weights = np.zeros((g.shape[0], 2, 2))
    weights[:, CPG1, CPG2] = g[:, 6]
    weights[:, CPG2, CPG1] = g[:, 6]
    return params, weights


def stage2_arrays(
    genes: Any, oscillator_genes: Any, frequency_hz: float, i23_scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(params (P, 3, 8), weights (P, 3, 3)) of the PHASES network; CPG3 varies per member."""
    cpg3 = gene_array(genes, STAGE2_GENES, "stage-2 genes")
    osc = gene_array(oscillator_genes, STAGE1_GENES, "oscillator genes")
    if osc.shape[0] != 1:
        raise NetworkError(f"oscillator genes: expected one chromosome of {len(STAGE1_GENES)} genes, got {osc.shape[0]}")
    scale = float(i23_scale)
    if not math.isfinite(scale):
        raise NetworkError(f"i23_scale must be finite, got {i23_scale!r}")
    P = cpg3.shape[0]
    t_reset = t_reset_for(frequency_hz)
    params = np.empty((P, 3, len(PARAM_FIELDS)))
    params[:, CPG1] = params[:, CPG2] = _neuron_rows(osc[:, :6], t_reset)
    params[:, CPG3] = _neuron_rows(cpg3[:, :6], t_reset)
    weights = np.zeros((P, 3, 3))
    weights[:, CPG1, CPG2] = weights[:, CPG2, CPG1] = osc[0, 6]
    weights[:, CPG2, CPG3] = cpg3[:, 6] * scale
    return params, weights


def _network(params: np.ndarray, weights: np.ndarray, **kw: Any) -> Network:
    n = params.shape[0]
    neurons = tuple(
        Neuron(NAMES[i], *(float(x) for x in params[i, :COL_T_RESET]), t_reset=float(params[i, COL_T_RESET])) for i in range(n)
    )
    links = tuple(
        Connection(NAMES[j], NAMES[i], float(weights[j, i])) for j in range(n) for i in range(n) if weights[j, i] != 0
    )
    return Network(neurons=neurons, connections=links, **kw)


def stage1_network(genes: Any, frequency_hz: float, **kw: Any) -> Network:
    """The OSCILLATIONS half-centre as a `Network` (kw: h, order, integrator, name)."""
    params, weights = stage1_arrays(genes, frequency_hz)
    if params.shape[0] != 1:
        raise NetworkError("stage1_network takes one chromosome")
    kw.setdefault("name", f"stage1_{frequency_hz:g}Hz")
    return _network(params[0], weights[0], **kw)


def stage2_network(
    oscillator_genes: Any, cpg3_genes: Any, frequency_hz: float, i23_scale: float = 1.0, **kw: Any
) -> Network:
    """The Figure 46 network (half-centre + CPG3 inhibited by CPG2) as a `Network`."""
    params, weights = stage2_arrays(cpg3_genes, oscillator_genes, frequency_hz, i23_scale)
    if params.shape[0] != 1:
        raise NetworkError("stage2_network takes one CPG3 chromosome")
    kw.setdefault("name", f"stage2_{frequency_hz:g}Hz")
    return _network(params[0], weights[0], **kw)


# ---- scoring as pure functions of event times (NaN = event not reached) -------------


def _zero_if_unset(t: Any) -> np.ndarray:
    t = np.asarray(t, dtype=np.float64)
    return np.where(np.isnan(t), 0.0, t)


def oscillation_fitness(cpg2start: Any, cpg1start: Any, cpg1end: Any, frequency_hz: float) -> np.ndarray:
    """OSCILLATIONS fitness in s^2; unset (NaN) times count as 0 s, as in the thesis."""
    half_period = 0.5 / _positive_frequency(frequency_hz)
    c2s, c1s, c1e = (_zero_if_unset(t) for t in (cpg2start, cpg1start, cpg1end))
    error1 = (half_period - (c1s - c2s)) ** 2
    error2 = (half_period - (c1e - c1s)) ** 2
    error3 = np.where(np.isnan(np.asarray(cpg1end, dtype=np.float64)), NO_OSCILLATION_PENALTY, 0.0)
    return error1 + error2 + error3


def phase_deg(cpg1start: Any, cpg3start: Any, frequency_hz: float) -> np.ndarray:
    """360 (CPG3start - CPG1start) f in degrees, with the target f; unset times count as 0 s."""
    f = _positive_frequency(frequency_hz)
    return 360.0 * (_zero_if_unset(cpg3start) - _zero_if_unset(cpg1start)) * f


def phase_fitness(cpg1start: Any, cpg3start: Any, frequency_hz: float, target_phase_deg: float) -> np.ndarray:
    """PHASES fitness in deg^2: (p - phase)^2, + 100000 if CPG3start < CPG1start."""
    error1 = (float(target_phase_deg) - phase_deg(cpg1start, cpg3start, frequency_hz)) ** 2
    early = _zero_if_unset(cpg3start) < _zero_if_unset(cpg1start)
    return error1 + np.where(early, EARLY_PHASE_PENALTY, 0.0)


@dataclass(frozen=True)
class Events:
    """Steps of the state machine's events; None = not reached."""

    cpg2start: int | None
    cpg1start: int | None
    cpg1end: int | None
    cpg3start: int | None

    def times(self, h: float) -> tuple[float, float, float, float]:
        """(cpg2start, cpg1start, cpg1end, cpg3start) in s, NaN where not reached."""
        return tuple(math.nan if s is None else s * h for s in (self.cpg2start, self.cpg1start, self.cpg1end, self.cpg3start))


def events_from_spikes(spikes: Iterable[tuple[int, int]], n_steps: int | None = None) -> Events:
    """Replay the thesis' state machine on (step, neuron) spikes, in plain Python.

    Spikes are sorted into time, then neuron order (the order the thesis' loop sees
    them); spikes at step >= ``n_steps`` are outside the window. The kernel's `Watch`
    must agree with this on every run.
    """
    q = 0
    seen: list[int | None] = [None, None, None]
    cpg3start = None
    for step, neuron in sorted((int(s), int(i)) for s, i in spikes):
        if n_steps is not None and step >= n_steps:
            break
        if neuron == CAPTURE[0] and cpg3start is None and CAPTURE[1] <= q <= CAPTURE[2]:
            cpg3start = step
        if neuron == SEQUENCE[q]:
            seen[q] = step
            q += 1
            if q == len(SEQUENCE):
                break
    return Events(seen[0], seen[1], seen[2], cpg3start)


# ---- the objectives, vectorised over a population -------------------------------------


def _times(steps: np.ndarray, h: float) -> np.ndarray:
    return np.where(steps >= 0, steps * h, np.nan)


@dataclass
class OscillationScores:
    fitness: np.ndarray  # (P,) s^2, +inf for diverged members
    cpg2start: np.ndarray  # (P,) s, NaN = not reached
    cpg1start: np.ndarray
    cpg1end: np.ndarray
    measured_frequency_hz: np.ndarray  # 1 / (cpg1end - cpg2start), NaN if unknown
    diverged: np.ndarray  # (P,) bool


@dataclass
class PhaseScores:
    fitness: np.ndarray  # (P,) deg^2, +inf for diverged members
    cpg1start: np.ndarray  # (P,) s, NaN = not reached
    cpg3start: np.ndarray
    measured_phase_deg: np.ndarray  # (P,) with the target f; NaN if an event is missing
    diverged: np.ndarray  # (P,) bool


def oscillations(
    genes: Any, frequency_hz: float, *, h: float = DEFAULT_H, integrator: str = "split"
) -> OscillationScores:
    """Score stage-1 chromosomes (P, 7) for target frequency f (one kernel call)."""
    f = _positive_frequency(frequency_hz)
    params, weights = stage1_arrays(genes, f)
    res = simulate_population(
        params, weights, steps_for(2.0 / f, h), h=h, integrator=integrator, watch=Watch(SEQUENCE), spikes=False
    )
    c2s, c1s, c1e = (_times(res.sequence_steps[:, k], h) for k in range(3))
    diverged = res.diverged[:, 0] >= 0
    fitness = np.where(diverged, np.inf, oscillation_fitness(c2s, c1s, c1e, f))
    with np.errstate(divide="ignore"):
        period = c1e - c2s
        measured = np.where(period > 0, 1.0 / np.where(period > 0, period, 1.0), np.nan)
    return OscillationScores(fitness, c2s, c1s, c1e, measured, diverged)


def phases(
    genes: Any,
    oscillator_genes: Any,
    frequency_hz: float,
    phase_deg_target: float,
    *,
    i23_scale: float = 1.0,
    h: float = DEFAULT_H,
    integrator: str = "split",
) -> PhaseScores:
    """Score stage-2 chromosomes (P, 7) of CPG3 against target phase p (one kernel call).

    A member stops as soon as CPG1start and CPG3start are both known (its score
    cannot change afterwards), or at CPG1end, or at the end of the window.
    """
    f = _positive_frequency(frequency_hz)
    params, weights = stage2_arrays(genes, oscillator_genes, f, i23_scale)
    watch = Watch(SEQUENCE, captures=(CAPTURE,), stop_q=2)
    res = simulate_population(params, weights, steps_for(2.0 / f, h), h=h, integrator=integrator, watch=watch,
                              spikes=False)
    c1s = _times(res.sequence_steps[:, 1], h)
    c3s = _times(res.capture_steps[:, 0], h)
    diverged = res.diverged[:, 0] >= 0
    fitness = np.where(diverged, np.inf, phase_fitness(c1s, c3s, f, phase_deg_target))
    measured = np.where(np.isnan(c1s) | np.isnan(c3s), np.nan, 360.0 * (c3s - c1s) * f)
    return PhaseScores(fitness, c1s, c3s, measured, diverged)


__all__ = (
    "STAGE1_GENES",
    "STAGE2_GENES",
    "t_reset_for",
    "stage1_arrays",
    "stage2_arrays",
    "stage1_network",
    "stage2_network",
    "oscillation_fitness",
    "phase_fitness",
    "phase_deg",
    "Events",
    "events_from_spikes",
    "oscillations",
    "phases",
    "OscillationScores",
    "PhaseScores",
)
