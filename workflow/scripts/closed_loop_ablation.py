"""Rule closed_loop_ablation (NOT ON THE REDBOT): the GA with a body-pitch sensor, asking whether pitch-free walking needs one."""

import json
from dataclasses import replace
from pathlib import Path

from cpg.model.controller import load_controller
from cpg.physics.evaluate import json_ready
from cpg.pipeline import setup
from cpg.plots.closed_loop import plot_history
from cpg.protocols.closed_loop import base_genome, evolve, history_rows, plant_from_config

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, base, pitch = smk.config["closed_loop"], smk.wildcards.base, smk.wildcards.pitch
f = float(smk.params.frequency_hz)
ctl = load_controller(smk.params.path)
genome = base_genome(cfg, base, ctl, smk.params.path, ablation=True)
plant = replace(plant_from_config(smk.config["physics"], cfg, pitch, smk.input.geometry, smk.input.servos), pitch_sensor=True)
seed = int(cfg["seed"]) + 1000 * sorted(cfg["bases"]).index(base) + 500  # its own stream
result = evolve(plant, ctl, genome, f, cfg, seed, progress=lambda row: log(f"generation {row['generation']}: {row}"))
rows = history_rows(result)
terms = [{**t, "input": "torso pitch (ablation)"} if t["input"] == "drive" else t for t in result["terms"]]
Path(smk.output.result).write_text(json.dumps(json_ready({"base": base, "pitch": pitch, "seed": seed, "ablation": "body pitch sensor",
                                                          "terms": terms, "generations": rows, "selection": result["selection"],
                                                          "evaluations": result["evaluations"]}), indent=1))
plot_history(rows, f"{base}, pitch {pitch}, + pitch sensor (not on the RedBot)", smk.output.figure)
log(f"evolved terms: {terms}")
