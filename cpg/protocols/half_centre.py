"""Thesis chapters 8-10 as library functions: RK4 check, single neurons, half-centre oscillators,
and the section 9.3 NSGA-II spike-count search.

Choices where the thesis is silent (docs/half_centre.md):
- Stepped tonic input (7.3): update k uses ``a = a_on`` when ``t_on <= k h < t_off``. Before
  t_on the state stays exactly 0; the firing segment runs on the simulator kernel; after
  t_off the neuron decays without input (it provably cannot reach threshold there: v is
  pulled towards ``g d / (b + g) <= 0``) and that decay uses the same RK4 scheme.
- HCO frequency: a cycle runs from one burst onset of the first neuron to the next; a burst
  onset is a spike whose previous spike in the pair came from the other neuron. The time to
  steady state is the onset of the first cycle from which every later complete cycle stays
  within a relative tolerance of the last complete cycle's frequency.
- Spike-count windows (9.3): one run of steps_for(0.334 s) = 168 steps; n1 counts spikes at
  t <= 0.168 s (steps 0..84, the thesis' first objective's whole run), n2 those at
  0.168 < t <= 0.334 s (steps 85..167). tau's lower bound 0 (table05) cannot be simulated
  (dg/dt = -g/tau); the search floors it at `SpikeCountSpec.tau_floor`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from cpg.analysis.bursts import alternation_onsets
from cpg.errors import UserError
from cpg.io.tables import read_table
from cpg.model.builders import HCO_NAMES, half_centre
from cpg.model.network import DEFAULT_H, PARAM_FIELDS, Network, Neuron
from cpg.sim import equations
from cpg.sim.kernel import SimResult, simulate, simulate_population, steps_for

NEURON_FIELDS = ("vthresh", "a", "b", "ginc", "d", "tau", "c")


# --- tables -------------------------------------------------------------------------------

def _neuron(name: str, row: Mapping[str, float], t_reset: float | None, **override: float) -> Neuron:
    values = {f: float(override[f]) if f in override else float(row[f]) for f in NEURON_FIELDS}
    return Neuron(name, t_reset=t_reset, **values)


def hco_network(row: Mapping[str, float], *, t_reset: float | None, name: str, integrator: str = "split") -> Network:
    """Two identical neurons with mutual inhibition I12 (CPG1 -> CPG2) and I21 (CPG2 -> CPG1)."""
    params = {**{f: float(row[f]) for f in NEURON_FIELDS}, "t_reset": t_reset}
    neurons, links = half_centre(params, float(row["I12"]), float(row["I21"]), HCO_NAMES)
    return Network(tuple(neurons), tuple(links), name=name, integrator=integrator)


def table04_networks(path: str | Path, integrator: str = "split") -> dict[str, Network]:
    """table04's half-centre as plain IFA (no t_reset) and as IFA2 (its t_reset)."""
    df = read_table(path, ("model",) + NEURON_FIELDS + ("I12", "I21", "t_reset_s"), text=("model",))
    out = {}
    for _, row in df.iterrows():
        model = str(row["model"])
        t_reset = None if pd.isna(row["t_reset_s"]) else float(row["t_reset_s"])
        out[model] = hco_network(row, t_reset=t_reset, name=f"table04_{model}", integrator=integrator)
    if set(out) != {"IFA", "IFA2"}:
        raise UserError(f"{path}: expected one IFA and one IFA2 row, found models {sorted(out)}")
    return out


def table07_network(path: str | Path, integrator: str = "split") -> Network:
    """table07's 1.5 Hz half-centre (IFA2, NSGA-II single-neuron parameters, I by trial and error)."""
    df = read_table(path, NEURON_FIELDS + ("I12", "I21", "t_reset_s"))
    row = df.iloc[0]
    return hco_network(row, t_reset=float(row["t_reset_s"]), name="table07_hco_1p5hz", integrator=integrator)


def table11_neurons(path: str | Path) -> dict[str, Neuron]:
    """table11's demo neurons (plain IFA); their tonic input is stepped by `stepped_input_run`."""
    df = read_table(path, ("demo", "b", "d", "ginc", "tau", "vthresh", "c"), text=("demo",))
    return {str(r["demo"]): _neuron(str(r["demo"]), r, None, a=0.0) for _, r in df.iterrows()}


# --- RK4 check (7.2) ----------------------------------------------------------------------

@dataclass(frozen=True)
class RK4Check:
    t: np.ndarray
    x: np.ndarray
    exact: np.ndarray

    @property
    def max_abs_error(self) -> float:
        return float(np.max(np.abs(self.x - self.exact)))

    @property
    def max_rel_error(self) -> float:
        return float(np.max(np.abs(self.x - self.exact) / self.exact))


def rk4_check(t_end: float = 1.0, h: float = DEFAULT_H) -> RK4Check:
    """dx/dt = x, x(0) = 1 by the simulator's own RK4 step, against e^t.

    The step is `equations.rk4_step` on dv/dt = a + I - b v - g (v - d) with a = I = g = d = 0 and
    b = -1, which is exactly dv/dt = v (0 - (-1 v) - 0 is v in floating point too).
    """
    n = steps_for(t_end, h)
    t = np.arange(n) * h
    x = np.empty(n)
    x[0] = 1.0
    h = float(h)
    half, sixth = 0.5 * h, h / 6.0
    for k in range(1, n):
        x[k], _ = equations.rk4_step(True, float(x[k - 1]), 0.0, 0.0, -1.0, 0.0, 1.0, 0.0, h, half, sixth, 2.0)
    return RK4Check(t=t, x=x, exact=np.exp(t))


# --- single neuron with a stepped tonic input (7.3) -------------------------------------

@dataclass(frozen=True)
class SteppedRun:
    result: SimResult  # the whole run, one member, one neuron (traces included)
    a: np.ndarray  # tonic input used by each update

    @property
    def t(self) -> np.ndarray:
        return np.arange(len(self.a)) * self.result.h

    def spike_times(self) -> np.ndarray:
        return self.result.spikes(0)[0] * self.result.h


def stepped_input_run(
    neuron: Neuron, a_on: float, *, t_on: float, t_off: float, duration: float,
    h: float = DEFAULT_H, integrator: str = "split",
) -> SteppedRun:
    """One neuron whose tonic input is 0, then `a_on` on [t_on, t_off), then 0 again.

    Plain IFA only (``neuron.t_reset is None``): the input-free decay after t_off does not
    model IFA2's t_reset, so an IFA2 neuron raises `UserError`.
    """
    if not 0 <= t_on < t_off <= duration:
        raise UserError(f"stepped input needs 0 <= t_on < t_off <= duration, got {t_on}, {t_off}, {duration}")
    if neuron.t_reset is not None:
        raise UserError(f"neuron {neuron.name}: stepped-input demo takes a plain IFA neuron; its input-free decay "
                        f"does not apply IFA2's t_reset (got t_reset = {neuron.t_reset!r} s)")
    if neuron.d > 0 or neuron.c > neuron.vthresh:
        raise UserError(f"neuron {neuron.name}: stepped-input demo needs d <= 0 and c <= vthresh (input-free rest below threshold)")
    n = steps_for(duration, h)
    k_on, k_off = (min(n, int(math.ceil(x / h - 1e-9))) for x in (t_on, t_off))
    v = np.zeros(n)
    g = np.zeros(n)
    raster = np.zeros(n, dtype=np.uint8)
    if k_off > k_on:
        driven = Network((replace(neuron, a=float(a_on)),), h=h, integrator=integrator, name=neuron.name)
        seg = simulate(driven, n_steps=k_off - k_on, traces=True)
        v[k_on:k_off] = seg.v[0, :, 0]
        g[k_on:k_off] = seg.g[0, :, 0]
        raster[k_on:k_off] = seg.raster[0, :, 0]
    # the input-free decay: the model's RK4 step with a = 0 and no input current (no threshold: it cannot be reached)
    split, b, d, tau = integrator == "split", float(neuron.b), float(neuron.d), float(neuron.tau)
    h = float(h)
    half, sixth = 0.5 * h, h / 6.0
    for k in range(max(k_off, 1), n):
        v[k], g[k] = equations.rk4_step(split, float(v[k - 1]), float(g[k - 1]), 0.0, b, d, tau, 0.0, h, half, sixth, 2.0)
    a = np.zeros(n)
    a[k_on:k_off] = a_on
    result = SimResult(
        raster=raster[None, :, None],
        steps_run=np.array([n]),
        sequence_steps=np.zeros((1, 0), dtype=np.int64),
        capture_steps=np.zeros((1, 0), dtype=np.int64),
        diverged=np.full((1, 2), -1, dtype=np.int64),
        v=v[None, :, None],
        g=g[None, :, None],
        h=h,
    )
    return SteppedRun(result=result, a=a)


# --- half-centre cycles -------------------------------------------------------------------

@dataclass(frozen=True)
class HCOCycles:
    """Burst timing of a two-neuron half-centre; cycle i runs from onset i to onset i + 1 of CPG1."""

    onsets_s: np.ndarray
    other_onsets_s: np.ndarray
    frequency_hz: np.ndarray  # per complete cycle
    steady_from_s: float  # onset of the first cycle of the steady run (nan without a complete cycle)
    steady_hz: float  # frequency of the last complete cycle

    @property
    def first_hz(self) -> float:
        return float(self.frequency_hz[0]) if len(self.frequency_hz) else math.nan

    @property
    def phase_deg(self) -> np.ndarray:
        """Per cycle: 360 * (CPG2 onset - CPG1 onset) / period (180 for a perfect half-centre)."""
        out = []
        for t0, t1 in zip(self.onsets_s[:-1], self.onsets_s[1:]):
            inside = self.other_onsets_s[(self.other_onsets_s > t0) & (self.other_onsets_s < t1)]
            out.append(360.0 * (inside[0] - t0) / (t1 - t0) if len(inside) else math.nan)
        return np.asarray(out)


def hco_cycles(raster: np.ndarray, h: float, steady_tolerance: float = 0.01) -> HCOCycles:
    """Cycle frequencies and time to steady state of a (steps, 2) spike raster."""
    onsets = alternation_onsets(raster, 0) * h
    other = alternation_onsets(raster, 1) * h
    freq = 1.0 / np.diff(onsets) if len(onsets) > 1 else np.zeros(0)
    if len(freq) == 0:
        return HCOCycles(onsets, other, freq, math.nan, math.nan)
    final = freq[-1]
    off = np.abs(freq - final) > steady_tolerance * final
    first_steady = int(np.flatnonzero(off)[-1] + 1) if off.any() else 0
    return HCOCycles(onsets, other, freq, float(onsets[first_steady]), float(final))


# --- the section 9.3 spike-count search ---------------------------------------------------

SEARCH_GENES = ("a", "ginc", "d", "tau")


@dataclass(frozen=True)
class SpikeCountSpec:
    """What the NSGA-II of section 9.3 optimises: one IFA2 neuron's spike counts in two windows."""

    bounds: np.ndarray  # (4, 2) min, max of `SEARCH_GENES`
    fixed: Mapping[str, float] = field(default_factory=lambda: {"vthresh": 0.4, "c": 0.0, "b": 50.0, "t_reset": 0.2})
    targets: tuple[int, int] = (15, 5)
    window_ends_s: tuple[float, float] = (0.168, 0.334)
    tau_floor: float = 1e-3
    h: float = DEFAULT_H
    integrator: str = "split"

    @property
    def split_step(self) -> int:
        """First step of the second window (steps before it are in the first)."""
        return steps_for(self.window_ends_s[0], self.h)

    @property
    def n_steps(self) -> int:
        return steps_for(self.window_ends_s[1], self.h)

    @property
    def search_bounds(self) -> np.ndarray:
        b = np.array(self.bounds, dtype=float)
        b[SEARCH_GENES.index("tau"), 0] = max(b[SEARCH_GENES.index("tau"), 0], self.tau_floor)
        return b


def read_bounds(path: str | Path) -> np.ndarray:
    """table05 as a (4, 2) array in `SEARCH_GENES` order."""
    df = read_table(path, ("parameter", "min", "max"), text=("parameter",))
    rows = {str(p): (float(lo), float(hi)) for p, lo, hi in zip(df["parameter"], df["min"], df["max"])}
    missing = [g for g in SEARCH_GENES if g not in rows]
    if missing:
        raise UserError(f"{path}: no bounds row for parameter {missing[0]!r}")
    bounds = np.array([rows[g] for g in SEARCH_GENES])
    bad = np.flatnonzero(bounds[:, 0] >= bounds[:, 1])
    if len(bad):
        raise UserError(f"{path}: parameter {SEARCH_GENES[bad[0]]!r}: min must be below max")
    return bounds


def gene_params(genes: np.ndarray, spec: SpikeCountSpec) -> np.ndarray:
    """(P, 4) genes -> (P, 1, 8) neuron parameters with the fixed fields filled in."""
    genes = np.atleast_2d(np.asarray(genes, dtype=float))
    params = np.zeros((len(genes), 1, len(PARAM_FIELDS)))
    for name, value in spec.fixed.items():
        params[:, 0, PARAM_FIELDS.index(name)] = value
    for k, name in enumerate(SEARCH_GENES):
        params[:, 0, PARAM_FIELDS.index(name)] = genes[:, k]
    tau = params[:, 0, PARAM_FIELDS.index("tau")]
    params[:, 0, PARAM_FIELDS.index("tau")] = np.maximum(tau, spec.tau_floor)
    return params


def spike_counts(genes: np.ndarray, spec: SpikeCountSpec) -> tuple[np.ndarray, np.ndarray]:
    """(n1, n2) spike counts of each gene vector's neuron in the two windows."""
    params = gene_params(genes, spec)
    weights = np.zeros((len(params), 1, 1))
    res = simulate_population(params, weights, spec.n_steps, h=spec.h, integrator=spec.integrator)
    spikes = res.raster[:, :, 0].astype(np.int64)
    k = spec.split_step
    return spikes[:, :k].sum(axis=1), spikes[:, k:].sum(axis=1)


def count_objectives(n1: np.ndarray, n2: np.ndarray, targets: tuple[int, int] = (15, 5)) -> np.ndarray:
    """The thesis' two objectives (15 - n1)^2 and (5 - n2)^2, as a (P, 2) array."""
    n1 = np.asarray(n1, dtype=float)
    n2 = np.asarray(n2, dtype=float)
    return np.stack([(targets[0] - n1) ** 2, (targets[1] - n2) ** 2], axis=-1)


@dataclass(frozen=True)
class SearchRepeat:
    """One NSGA-II run: its final population (the thesis plots its 20 solutions)."""

    seed: int
    genes: np.ndarray  # (pop, 4)
    n1: np.ndarray
    n2: np.ndarray
    objectives: np.ndarray  # (pop, 2)
    best_per_generation: np.ndarray  # (n_gen,) min of f1 + f2 in each generation's population

    @property
    def best(self) -> int:
        """Index of the solution with the smallest f1 + f2 (ties: smaller f1, then lower index)."""
        total = self.objectives.sum(axis=1)
        return int(np.lexsort((np.arange(len(total)), self.objectives[:, 0], total))[0])


def run_nsga2(
    spec: SpikeCountSpec, seed: int, *, population: int = 20, generations: int = 10,
    progress: Callable[[str], None] | None = None,
) -> SearchRepeat:
    """pymoo's NSGA-II (default SBX crossover and polynomial mutation) on the spike counts."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    bounds = spec.search_bounds

    class SpikeCountProblem(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=len(SEARCH_GENES), n_obj=2, xl=bounds[:, 0], xu=bounds[:, 1])

        def _evaluate(self, x, out, *args, **kwargs):
            out["F"] = count_objectives(*spike_counts(x, spec), spec.targets)

    best: list[float] = []

    class Progress(Callback):
        def notify(self, algorithm):
            F = algorithm.pop.get("F")
            best.append(float(F.sum(axis=1).min()))
            if progress:
                k = int(np.argmin(F.sum(axis=1)))
                progress(
                    f"seed {seed}: generation {algorithm.n_gen}/{generations}, {algorithm.evaluator.n_eval} evaluations, "
                    f"best f1+f2 = {best[-1]:g} (f1 {F[k, 0]:g}, f2 {F[k, 1]:g})"
                )

    res = minimize(
        SpikeCountProblem(), NSGA2(pop_size=population), ("n_gen", generations),
        seed=int(seed), callback=Progress(), verbose=False,
    )
    genes = res.pop.get("X")
    n1, n2 = spike_counts(genes, spec)
    return SearchRepeat(
        seed=int(seed), genes=genes, n1=n1, n2=n2,
        objectives=count_objectives(n1, n2, spec.targets), best_per_generation=np.asarray(best),
    )


def best_of(repeats: Sequence[SearchRepeat]) -> tuple[int, int]:
    """(repeat, solution) of the smallest f1 + f2 over all repeats (ties: earlier repeat)."""
    totals = [r.objectives[r.best].sum() for r in repeats]
    k = int(np.argmin(totals))
    return k, repeats[k].best
