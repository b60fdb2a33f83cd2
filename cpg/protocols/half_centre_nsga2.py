"""The section 9.3 spike-count search as the pipeline runs it (rule half_centre_nsga2): the search
settings from the config, the seeded NSGA-II repeats, their rows for the two CSVs and the summary
of results/half_centre/nsga2.json. The search itself is `cpg.protocols.half_centre.run_nsga2`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterator, Mapping, Sequence

import numpy as np

from cpg.io.tables import read_table
from cpg.protocols.half_centre import (
    SEARCH_GENES, SearchRepeat, SpikeCountSpec, best_of, read_bounds, run_nsga2, spike_counts,
)

POPULATION_HEADER = ["repeat", "seed", "solution", *SEARCH_GENES, "n1", "n2", "f1", "f2", "best_of_repeat"]
GENERATIONS_HEADER = ["repeat", "seed", "generation", "best_f1_plus_f2"]


def spike_count_spec(nsga2: Mapping, integrator: str) -> SpikeCountSpec:
    """The search's bounds (table05), fixed parameters, targets and windows from config half_centre.nsga2."""
    return SpikeCountSpec(
        bounds=read_bounds(nsga2["bounds"]),
        fixed={k: float(v) for k, v in nsga2["fixed"].items()},
        targets=tuple(nsga2["targets"]),
        window_ends_s=tuple(nsga2["window_ends_s"]),
        tau_floor=nsga2["tau_floor"],
        integrator=integrator,
    )


def run_repeats(spec: SpikeCountSpec, nsga2: Mapping, log: Callable[[str], None]) -> list[SearchRepeat]:
    """One NSGA-II run per configured seed (the thesis ran 4 trials)."""
    repeats = []
    for k, seed in enumerate(nsga2["seeds"]):
        log(f"repeat {k + 1}/{len(nsga2['seeds'])} (seed {seed})")
        rep = run_nsga2(spec, seed, population=nsga2["population"], generations=nsga2["generations"], progress=log)
        log(f"repeat {k + 1}: best solution {rep.best + 1}: {rep.n1[rep.best]} / {rep.n2[rep.best]} spikes")
        repeats.append(rep)
    return repeats


def population_rows(repeats: Sequence[SearchRepeat]) -> Iterator[list]:
    """Every repeat's final population: genes (repr, every digit), spike counts, objectives, best flag."""
    for k, rep in enumerate(repeats):
        for i in range(len(rep.n1)):
            yield [k + 1, rep.seed, i + 1, *(repr(float(x)) for x in rep.genes[i]), int(rep.n1[i]), int(rep.n2[i]),
                   float(rep.objectives[i, 0]), float(rep.objectives[i, 1]), int(i == rep.best)]


def generation_rows(repeats: Sequence[SearchRepeat]) -> Iterator[list]:
    """Per repeat and generation, the best f1 + f2."""
    for k, rep in enumerate(repeats):
        for g, value in enumerate(rep.best_per_generation, start=1):
            yield [k + 1, rep.seed, g, value]


def summary(repeats: Sequence[SearchRepeat], spec: SpikeCountSpec, table07: str | Path) -> dict:
    """The best solution overall and per repeat, exact hits of the targets, and the spike counts of
    table07's neuron (the thesis' pick from this search) in the same windows."""
    k_best, i_best = best_of(repeats)
    best = repeats[k_best]
    row = read_table(table07, SEARCH_GENES).iloc[0]
    t7_n1, t7_n2 = spike_counts(np.array([[float(row[g]) for g in SEARCH_GENES]]), spec)
    return {
        "best": {"repeat": k_best + 1, "seed": best.seed, "solution": i_best + 1,
                 "genes": dict(zip(SEARCH_GENES, best.genes[i_best].tolist())),
                 "n1": int(best.n1[i_best]), "n2": int(best.n2[i_best]), "f1_plus_f2": float(best.objectives[i_best].sum())},
        "best_per_repeat": [{"repeat": k + 1, "seed": r.seed, "solution": r.best + 1, "n1": int(r.n1[r.best]),
                             "n2": int(r.n2[r.best])} for k, r in enumerate(repeats)],
        "exact_hits_per_repeat": [int(((r.n1 == spec.targets[0]) & (r.n2 == spec.targets[1])).sum()) for r in repeats],
        "table07_single_neuron": {"n1": int(t7_n1[0]), "n2": int(t7_n2[0])},
        "windows_steps": [[0, spec.split_step - 1], [spec.split_step, spec.n_steps - 1]],
    }
