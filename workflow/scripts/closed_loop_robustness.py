"""Rule closed_loop_robustness: open loop against closed loop on the same scenarios and seeds, every trial (item 3)."""

import json
from pathlib import Path

from cpg.model.controller import load_controller
from cpg.physics.evaluate import json_ready
from cpg.pipeline import setup
from cpg.protocols.closed_loop import plant_from_config, robustness_rows

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, base, pitch = smk.config["closed_loop"], smk.wildcards.base, smk.wildcards.pitch
f = float(smk.params.frequency_hz)
controllers = {"open loop": load_controller(smk.params.path), "closed loop": load_controller(smk.input.controller)}
plant = plant_from_config(smk.config["physics"], cfg, pitch, smk.input.geometry, smk.input.servos)
rows = robustness_rows(plant, controllers, cfg["robustness"], f, pitch, progress=lambda k, n: log(f"trial {k}/{n}"))
Path(smk.output.rows).write_text(json.dumps(json_ready({"base": base, "pitch": pitch, "frequency_hz": f, "rows": rows})))
log(f"{len(rows)} rows")
