"""Rule physics_search: the breeder GA tunes the Canonical readout at one frequency for speed in the contact simulation."""

import json
from pathlib import Path

from cpg.physics import Simulator
from cpg.physics.evaluate import json_ready, run_duration_s, settings_from_config
from cpg.physics.gaits import load_gait
from cpg.physics.search import search_readout
from cpg.pipeline import setup
from cpg.plots.physics import plot_search
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
f = float(smk.wildcards.f)
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
sim = Simulator(geo, servos, settings_from_config(cfg, pitch=cfg["search"]["pitch"]))
base = load_gait(cfg["commands"], smk.params.path, f, run_duration_s(cfg, f))
seed = int(cfg["search"]["seed"]) + int(round(1000 * f))  # one stream per frequency
result = search_readout(sim, base, f, geo, servos, cfg, seed)
log(f"{f:g} Hz: {result['evaluations']} GA evaluations on the {result['evaluator']}, {result['evaluations_per_cpu_s']:.2f} per CPU s")
for name, d in result["designs"].items():
    log(f"{f:g} Hz {name}: {d}")
Path(smk.output.result).write_text(json.dumps(json_ready(result), indent=1))
plot_search(result["history"], f"Canonical {f:g} Hz readout", smk.output.figure)
