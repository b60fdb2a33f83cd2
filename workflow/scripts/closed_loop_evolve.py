"""Rule closed_loop_evolve: the breeder GA evolves one base controller's sensor feedback in one reading of the pole."""

import json
from dataclasses import replace
from pathlib import Path

import pandas as pd

from cpg.model.controller import load_controller, save_controller
from cpg.physics.evaluate import json_ready
from cpg.pipeline import setup
from cpg.plots.closed_loop import plot_history
from cpg.protocols.closed_loop import base_genome, evolve, history_rows, plant_from_config

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, base, pitch = smk.config["closed_loop"], smk.wildcards.base, smk.wildcards.pitch
f = float(smk.params.frequency_hz)
ctl = load_controller(smk.params.path)
genome = base_genome(cfg, base, ctl, smk.params.path)
plant = plant_from_config(smk.config["physics"], cfg, pitch, smk.input.geometry, smk.input.servos)
seed = int(cfg["seed"]) + 1000 * sorted(cfg["bases"]).index(base) + (1 if pitch == "free" else 0)  # one stream per job
result = evolve(plant, ctl, genome, f, cfg, seed, progress=lambda row: log(f"generation {row['generation']}: {row}"))
evolved = genome.controller(ctl, result["best_genes"], name=f"{ctl.name}_closed_loop_{pitch}")
evolved = replace(evolved, provenance={"stage": "closed_loop", "base": base, "base_file": smk.params.path, "pitch": pitch,
                                       "seed": seed, "frequency_hz": f})
save_controller(evolved, smk.output.controller)
rows = history_rows(result)
pd.DataFrame(rows).to_csv(smk.output.history, index=False)
Path(smk.output.result).write_text(json.dumps(json_ready({"base": base, "pitch": pitch, "seed": seed, "frequency_hz": f,
                                                          "terms": result["terms"], "generations": rows, "selection": result["selection"],
                                                          "evaluations": result["evaluations"]}), indent=1))
plot_history(rows, f"{base}, pitch {pitch}", smk.output.figure)
log(f"evolved terms: {result['terms']}")
