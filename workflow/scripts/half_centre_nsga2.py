"""Rule half_centre_nsga2: the section 9.3 spike-count search, seeded NSGA-II repeats
(cpg.protocols.half_centre_nsga2).

Writes every repeat's final population (genes, spike counts, objectives) to a CSV, the
per-generation best to another, and the Figures 24-27 bar charts.
"""

import csv
import json

from cpg.pipeline import setup
from cpg.plots import half_centre as plots
from cpg.protocols import half_centre_nsga2 as search

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["half_centre"]["nsga2"]
spec = search.spike_count_spec(cfg, smk.config["half_centre"]["integrators"][0])
log(f"windows: steps 0..{spec.split_step - 1} and {spec.split_step}..{spec.n_steps - 1}; bounds {spec.search_bounds.tolist()}")
repeats = search.run_repeats(spec, cfg, log)
for path, header, rows in ((smk.output.population, search.POPULATION_HEADER, search.population_rows(repeats)),
                           (smk.output.generations, search.GENERATIONS_HEADER, search.generation_rows(repeats))):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
summary = search.summary(repeats, spec, smk.config["half_centre"]["table07"]["table"])
log(f"best overall: repeat {summary['best']['repeat']} solution {summary['best']['solution']}: "
    f"{summary['best']['n1']} / {summary['best']['n2']}; table07 single neuron: {summary['table07_single_neuron']}")
with open(smk.output.summary, "w") as f:
    json.dump(summary, f, indent=2)
plots.plot_spike_counts(repeats, spec.targets, smk.output.fig_counts)
plots.plot_convergence(repeats, smk.output.fig_convergence)
log("done")
