"""Rule half_centre_nsga2: the section 9.3 spike-count search, 4 seeded NSGA-II repeats.

Writes every repeat's final population (genes, spike counts, objectives) to a CSV, the
per-generation best to another, and the Figures 24-27 bar charts.
"""

import csv
import json

import numpy as np

from cpg.protocols.half_centre import SEARCH_GENES, SpikeCountSpec, best_of, read_bounds, run_nsga2, spike_counts
from cpg.io.tables import read_table
from cpg.pipeline import setup
from cpg.plots import half_centre as plots

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["half_centre"]["nsga2"]
spec = SpikeCountSpec(
    bounds=read_bounds(cfg["bounds"]),
    fixed={k: float(v) for k, v in cfg["fixed"].items()},
    targets=tuple(cfg["targets"]),
    window_ends_s=tuple(cfg["window_ends_s"]),
    tau_floor=cfg["tau_floor"],
    integrator=smk.config["half_centre"]["integrators"][0],
)
log(f"windows: steps 0..{spec.split_step - 1} and {spec.split_step}..{spec.n_steps - 1}; bounds {spec.search_bounds.tolist()}")
repeats = []
for k, seed in enumerate(cfg["seeds"]):
    log(f"repeat {k + 1}/{len(cfg['seeds'])} (seed {seed})")
    rep = run_nsga2(spec, seed, population=cfg["population"], generations=cfg["generations"], progress=log)
    b = rep.best
    log(f"repeat {k + 1}: best solution {b + 1}: {rep.n1[b]} / {rep.n2[b]} spikes")
    repeats.append(rep)

with open(smk.output.population, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["repeat", "seed", "solution", *SEARCH_GENES, "n1", "n2", "f1", "f2", "best_of_repeat"])
    for k, rep in enumerate(repeats):
        for i in range(len(rep.n1)):
            w.writerow([k + 1, rep.seed, i + 1, *(repr(float(x)) for x in rep.genes[i]), int(rep.n1[i]), int(rep.n2[i]),
                        float(rep.objectives[i, 0]), float(rep.objectives[i, 1]), int(i == rep.best)])
with open(smk.output.generations, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["repeat", "seed", "generation", "best_f1_plus_f2"])
    for k, rep in enumerate(repeats):
        for g, value in enumerate(rep.best_per_generation, start=1):
            w.writerow([k + 1, rep.seed, g, value])
k_best, i_best = best_of(repeats)
best = repeats[k_best]
table07 = read_table(smk.config["half_centre"]["table07"]["table"], SEARCH_GENES).iloc[0]
t7_n1, t7_n2 = spike_counts(np.array([[float(table07[g]) for g in SEARCH_GENES]]), spec)
summary = {
    "best": {"repeat": k_best + 1, "seed": best.seed, "solution": i_best + 1,
             "genes": dict(zip(SEARCH_GENES, best.genes[i_best].tolist())),
             "n1": int(best.n1[i_best]), "n2": int(best.n2[i_best]), "f1_plus_f2": float(best.objectives[i_best].sum())},
    "best_per_repeat": [{"repeat": k + 1, "seed": r.seed, "solution": r.best + 1, "n1": int(r.n1[r.best]),
                         "n2": int(r.n2[r.best])} for k, r in enumerate(repeats)],
    "exact_hits_per_repeat": [int(((r.n1 == spec.targets[0]) & (r.n2 == spec.targets[1])).sum()) for r in repeats],
    "table07_single_neuron": {"n1": int(t7_n1[0]), "n2": int(t7_n2[0])},
    "windows_steps": [[0, spec.split_step - 1], [spec.split_step, spec.n_steps - 1]],
}
log(f"best overall: repeat {k_best + 1} solution {i_best + 1}: {summary['best']['n1']} / {summary['best']['n2']}; "
    f"table07 single neuron: {summary['table07_single_neuron']}")
with open(smk.output.summary, "w") as f:
    json.dump(summary, f, indent=2)
plots.plot_spike_counts(repeats, spec.targets, smk.output.fig_counts)
plots.plot_convergence(repeats, smk.output.fig_convergence)
log("done")
