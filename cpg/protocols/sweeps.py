"""Stage-1 (frequency) and stage-2 (phase) sweeps with behavioural memory (docs/model.md#parameter-search).

A sweep is an ordered list of targets solved one after another by the breeder GA;
each target's trial solution is the previous target's best (de Garis' behavioural
memory). The first trial is the table10 solution in stage 1 and, in stage 2, the
stage-1 oscillator genes of the first target's frequency (the thesis: "the 0.5 Hz
oscillator parameters" for the phase-vs-frequency sweeps, "that frequency's
oscillator" for the phase sweeps at 1 and 2 Hz). This module also replays printed
thesis tables through the simulator and summarises repeated runs over seeds.

Tables are written with every float as its ``repr`` (shortest exact round trip), so a
row replayed in any correct simulator gives the same spikes.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from cpg.errors import UserError
from cpg.io.csv import write_csv
from cpg.io.tables import read_table
from cpg.model.network import DEFAULT_H
from cpg.search.ga import HISTORY_FIELDS, GAResult, Problem, Search, search_from_settings
from cpg.search.objectives import STAGE1_GENES, STAGE2_GENES, oscillations, phases

STAGE1_COLUMNS = ("frequency_hz", *STAGE1_GENES, "fitness_s2", "generations", "measured_frequency_hz")
STAGE2_COLUMNS = (
    "frequency_hz", "phase_deg", *STAGE2_GENES, "I23_scale", "fitness_deg2", "generations", "measured_phase_deg",
)
HISTORY_COLUMNS = ("frequency_hz", "phase_deg", *HISTORY_FIELDS)
Progress = Callable[[str], None]


@dataclass(frozen=True)
class Target:
    frequency_hz: float
    phase_deg: float | None = None  # None in stage 1

    def label(self) -> str:
        return f"{self.frequency_hz:g} Hz" + ("" if self.phase_deg is None else f" at {self.phase_deg:g} deg")


@dataclass
class TargetResult:
    target: Target
    ga: GAResult
    measured: float  # Hz in stage 1, degrees in stage 2 (NaN if the event never happened)
    i23_scale: float = 1.0


def sweep_rng(seed: int, sweep: str) -> np.random.Generator:
    """The one generator of a sweep: a pure function of (seed, sweep name).

    Deriving it from the name lets every sweep (and every seed) run as its own job and
    still give the same bits as when run in any other order.
    """
    if not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        raise UserError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(sweep.encode())]))


def memory_sweep(
    targets: Sequence[Target],
    problem_for: Callable[[Target], Problem],
    first_trial: Sequence[float],
    ga: Search,
    rng: np.random.Generator,
    progress: Progress | None = None,
) -> list[tuple[Target, GAResult]]:
    """Solve targets in order, each seeded with the previous target's best genes."""
    trial = np.asarray(first_trial, dtype=np.float64)
    out = []
    for target in targets:
        result = ga.minimise(problem_for(target), trial, rng)
        out.append((target, result))
        trial = result.best_genes
        if progress:
            state = "met" if result.converged else "NOT met"
            progress(f"{target.label()}: fitness {result.best_fitness:.4g} after {result.generations} "
                     f"generation(s), threshold {state}")
    return out


def _bounds(genes: tuple[str, ...], bounds: Mapping[str, Sequence[float]] | None):
    if bounds is None:
        return None, None
    missing = [g for g in genes if g not in bounds]
    if missing:
        raise UserError(f"bounds: no [lower, upper] for gene(s) {', '.join(missing)}")
    lower = np.array([float(bounds[g][0]) for g in genes])
    upper = np.array([float(bounds[g][1]) for g in genes])
    return lower, upper


def stage1_sweep(
    frequencies_hz: Sequence[float],
    trial: Sequence[float],
    ga: Search,
    rng: np.random.Generator,
    *,
    h: float = DEFAULT_H,
    integrator: str = "split",
    bounds: Mapping[str, Sequence[float]] | None = None,
    progress: Progress | None = None,
) -> list[TargetResult]:
    """OSCILLATIONS for every frequency in order, from ``trial`` (the thesis: table10)."""
    lower, upper = _bounds(STAGE1_GENES, bounds)

    def problem(target: Target) -> Problem:
        f = target.frequency_hz
        return Problem(lambda X: oscillations(X, f, h=h, integrator=integrator).fitness, STAGE1_GENES, lower, upper)

    solved = memory_sweep([Target(float(f)) for f in frequencies_hz], problem, trial, ga, rng, progress)
    return [
        TargetResult(t, r, float(oscillations(r.best_genes[None], t.frequency_hz, h=h,
                                              integrator=integrator).measured_frequency_hz[0]))
        for t, r in solved
    ]


def nearest_seeded_stage1(
    frequencies_hz: Sequence[float],
    oscillators: Mapping[float, np.ndarray],
    ga: Search,
    rng: np.random.Generator,
    **kw: Any,
) -> list[TargetResult]:
    """Stage 1 for frequencies off the grid, each seeded by the nearest grid oscillator."""
    if not oscillators:
        raise UserError("no stage-1 oscillators to seed the extra frequencies from")
    grid = np.array(sorted(oscillators))
    out = []
    for f in frequencies_hz:
        nearest = float(grid[np.argmin(np.abs(grid - f))])
        out += stage1_sweep([f], oscillators[nearest], ga, rng, **kw)
    return out


def oscillator_for(oscillators: Mapping[float, np.ndarray], frequency_hz: float) -> np.ndarray:
    """The stage-1 genes for a frequency (matched to 1e-9 Hz), or a UserError saying what to add."""
    for f, genes in oscillators.items():
        if abs(f - frequency_hz) <= 1e-9:
            return genes
    raise UserError(
        f"no stage-1 oscillator for {frequency_hz!r} Hz (have {', '.join(f'{f:g}' for f in sorted(oscillators))}); "
        f"add it to stage1.extra_frequencies_hz"
    )


def stage2_sweep(
    targets: Sequence[Target],
    oscillators: Mapping[float, np.ndarray],
    ga: Search,
    rng: np.random.Generator,
    *,
    i23_scale: float = 1.0,
    h: float = DEFAULT_H,
    integrator: str = "split",
    bounds: Mapping[str, Sequence[float]] | None = None,
    progress: Progress | None = None,
) -> list[TargetResult]:
    """PHASES for every (frequency, phase) in order; first trial = first frequency's oscillator."""
    if not targets:
        raise UserError("a stage-2 sweep needs at least one target")
    for t in targets:
        oscillator_for(oscillators, t.frequency_hz)  # fail before any work if one is missing
    lower, upper = _bounds(STAGE2_GENES, bounds)

    def score(genes: np.ndarray, t: Target):
        osc = oscillator_for(oscillators, t.frequency_hz)
        return phases(genes, osc, t.frequency_hz, t.phase_deg, i23_scale=i23_scale, h=h, integrator=integrator)

    def problem(target: Target) -> Problem:
        return Problem(lambda X: score(X, target).fitness, STAGE2_GENES, lower, upper)

    first = oscillator_for(oscillators, targets[0].frequency_hz)
    solved = memory_sweep(targets, problem, first, ga, rng, progress)
    return [TargetResult(t, r, float(score(r.best_genes[None], t).measured_phase_deg[0]), i23_scale)
            for t, r in solved]


def phase_targets(frequencies_hz: Sequence[float], phases_deg: Sequence[float]) -> list[Target]:
    """Targets in sweep order: frequencies outer, phases inner."""
    return [Target(float(f), float(p)) for f in frequencies_hz for p in phases_deg]


def best_phase_fitness(frequency_hz: float, phase_deg: float, h: float = DEFAULT_H) -> float:
    """Lowest PHASES fitness any network can reach: event times are whole steps of h,
    so the phase moves in quanta of 360 f h degrees (2.34 deg at 3.25 Hz)."""
    quantum = 360.0 * frequency_hz * h
    k = max(0.0, math.floor(phase_deg / quantum))
    return min((phase_deg - k * quantum) ** 2, (phase_deg - (k + 1) * quantum) ** 2)


# ---- tables ----------------------------------------------------------------------------


def stage1_table(results: Sequence[TargetResult]) -> pd.DataFrame:
    rows = [
        (r.target.frequency_hz, *r.ga.best_genes, r.ga.best_fitness, r.ga.generations, r.measured)
        for r in results
    ]
    return pd.DataFrame(rows, columns=list(STAGE1_COLUMNS))


def stage2_table(results: Sequence[TargetResult]) -> pd.DataFrame:
    rows = [
        (r.target.frequency_hz, r.target.phase_deg, *r.ga.best_genes, r.i23_scale, r.ga.best_fitness,
         r.ga.generations, r.measured)
        for r in results
    ]
    return pd.DataFrame(rows, columns=list(STAGE2_COLUMNS))


def history_table(results: Sequence[TargetResult]) -> pd.DataFrame:
    """Per-generation history of every target, long format."""
    frames = []
    for r in results:
        df = pd.DataFrame(r.ga.history)
        df.insert(0, "phase_deg", np.nan if r.target.phase_deg is None else r.target.phase_deg)
        df.insert(0, "frequency_hz", r.target.frequency_hz)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)[list(HISTORY_COLUMNS)]


def write_table(df: pd.DataFrame, path: str | Path) -> None:
    """CSV with floats as repr (exact round trip), integers as integers (`cpg.io.csv.write_csv`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv(df, path)


def oscillators_from_table(df: pd.DataFrame, source: str = "stage-1 table") -> dict[float, np.ndarray]:
    """frequency -> stage-1 genes (vthresh, a, b, ginc, d, tau, I12)."""
    out: dict[float, np.ndarray] = {}
    for k, row in enumerate(df.itertuples(index=False)):
        genes = np.array([float(getattr(row, g)) for g in STAGE1_GENES])
        f = float(row.frequency_hz)
        if not (np.isfinite(genes).all() and math.isfinite(f)):
            raise UserError(f"{source}: row {k + 2} has a missing or non-finite value")
        out[f] = genes
    return out


# ---- replay of printed thesis tables -------------------------------------------------------


def replay_stage1(table: pd.DataFrame, *, threshold: float, h: float = DEFAULT_H,
                  integrator: str = "split") -> pd.DataFrame:
    """Score every printed stage-1 row (e.g. thesis table12) with OSCILLATIONS."""
    genes = table[list(STAGE1_GENES)].to_numpy(dtype=np.float64)
    out = table[["frequency_hz"]].copy()
    fitness, measured = [], []
    for f, g in zip(table["frequency_hz"], genes):
        s = oscillations(g[None], float(f), h=h, integrator=integrator)
        fitness.append(float(s.fitness[0]))
        measured.append(float(s.measured_frequency_hz[0]))
    out["measured_frequency_hz"] = measured
    out["fitness_s2"] = fitness
    out["reproduces"] = np.where(np.array(fitness) < threshold, "yes", "no")
    return out


def replay_stage2(table: pd.DataFrame, oscillators: Mapping[float, np.ndarray], *, threshold: float,
                  i23_scale: float = 1.0, h: float = DEFAULT_H, integrator: str = "split") -> pd.DataFrame:
    """Score every printed stage-2 row (thesis table13/14) with PHASES on the given oscillators."""
    genes = table[list(STAGE2_GENES)].to_numpy(dtype=np.float64)
    out = table[["frequency_hz", "phase_deg"]].copy()
    fitness, measured = [], []
    for f, p, g in zip(table["frequency_hz"], table["phase_deg"], genes):
        s = phases(g[None], oscillator_for(oscillators, float(f)), float(f), float(p),
                   i23_scale=i23_scale, h=h, integrator=integrator)
        fitness.append(float(s.fitness[0]))
        measured.append(float(s.measured_phase_deg[0]))
    out["measured_phase_deg"] = measured
    out["fitness_deg2"] = fitness
    out["reproduces"] = np.where(np.array(fitness) < threshold, "yes", "no")
    return out


# ---- statistics over seeds --------------------------------------------------------------------


def seed_statistics(per_seed: Mapping[int, pd.DataFrame], keys: Sequence[str], fitness: str,
                    threshold: float) -> pd.DataFrame:
    """Success rate and generations (median, max) per target over the seeds' result tables."""
    if not per_seed:
        raise UserError("statistics need at least one seed's results")
    frames = [df.assign(seed=seed) for seed, df in sorted(per_seed.items())]
    all_runs = pd.concat(frames, ignore_index=True)
    all_runs["met"] = all_runs[fitness] < threshold
    grouped = all_runs.groupby(list(keys), sort=False)
    return pd.DataFrame({
        "seeds": grouped["seed"].count(),
        "success_rate": grouped["met"].mean(),
        "generations_median": grouped["generations"].median(),
        "generations_max": grouped["generations"].max(),
        "fitness_worst": grouped[fitness].max(),
    }).reset_index()


# ---- from the pipeline config ------------------------------------------------------------------


def _stage_bounds(section: Mapping[str, Any]) -> Mapping[str, Sequence[float]] | None:
    return section["bounds"] if section.get("use_bounds") else None


def trial_from_csv(path: str | Path) -> np.ndarray:
    """The one-row stage-1 trial solution (thesis table10)."""
    df = read_table(path, STAGE1_GENES)
    if len(df) != 1:
        raise UserError(f"{path}: expected exactly one trial solution row, got {len(df)}")
    return df[list(STAGE1_GENES)].to_numpy(dtype=np.float64)[0]


def run_stage1(stage1: Mapping[str, Any], seed: int, progress: Progress | None = None,
               ) -> tuple[list[TargetResult], list[TargetResult]]:
    """The stage-1 grid sweep, then the extra frequencies (config section ``stage1``)."""
    ga = search_from_settings(stage1.get("ga"), stage1["threshold_s2"], stage1["max_generations"], "stage1.ga")
    kw = dict(h=stage1["h_s"], integrator=stage1["integrator"], bounds=_stage_bounds(stage1), progress=progress)
    grid = stage1_sweep(stage1["frequencies_hz"], trial_from_csv(stage1["trial_solution"]), ga,
                        sweep_rng(seed, "stage1"), **kw)
    oscillators = {r.target.frequency_hz: r.ga.best_genes for r in grid}
    extra = nearest_seeded_stage1(stage1["extra_frequencies_hz"], oscillators, ga,
                                  sweep_rng(seed, "stage1_extra"), **kw) if stage1["extra_frequencies_hz"] else []
    return grid, extra


def sweep_targets(spec: Mapping[str, Any], stage1_frequencies: Sequence[float]) -> list[Target]:
    freqs = stage1_frequencies if spec["frequencies_hz"] == "stage1" else spec["frequencies_hz"]
    return phase_targets(freqs, spec["phases_deg"])


def run_stage2(name: str, stage2: Mapping[str, Any], stage1: Mapping[str, Any],
               oscillators: Mapping[float, np.ndarray], seed: int, progress: Progress | None = None,
               ) -> list[TargetResult]:
    """One named stage-2 sweep of config section ``stage2`` on the given oscillators."""
    if name not in stage2["sweeps"]:
        raise UserError(f"stage2.sweeps has no sweep {name!r} (have {', '.join(stage2['sweeps'])})")
    spec = stage2["sweeps"][name]
    ga = search_from_settings(stage2.get("ga"), stage2["threshold_deg2"], stage2["max_generations"], "stage2.ga")
    return stage2_sweep(
        sweep_targets(spec, stage1["frequencies_hz"]), oscillators, ga, sweep_rng(seed, name),
        i23_scale=float(spec["i23_scale"]), h=stage1["h_s"], integrator=stage1["integrator"],
        bounds=_stage_bounds(stage2), progress=progress,
    )
