"""Rule physics_validation: the model against the thesis' hardware observations, both readings of the pole
(the runs and recordings: cpg.physics.validation_runs; the rows: cpg.physics.validation.validation_rows)."""

import json
from pathlib import Path

import pandas as pd

from cpg.physics.evaluate import json_ready
from cpg.physics.validation import validation_rows
from cpg.physics.validation_runs import validation_runs
from cpg.pipeline import setup
from cpg.plots.physics import plot_knee_fault
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
summaries = [json.loads(Path(p).read_text()) for p in smk.input.summaries]
disturbances = {(d["gait"], d["pitch"]): d for d in (json.loads(Path(p).read_text()) for p in smk.input.disturbances)}
v = validation_runs(smk.config, geo, servos, smk.params.dspic, smk.input.playback, disturbances, smk.params.readings,
                    Path(smk.output.recordings), log)

rows = validation_rows(summaries, v.runs, v.pushes, cfg["verdict"]["max_flight_excess_pp"])
pd.DataFrame(rows).to_csv(smk.output.table, index=False)
Path(smk.output.result).write_text(json.dumps(json_ready({"rows": rows, "runs": v.runs, "pushes": v.pushes}), indent=1))
plot_knee_fault(v.figures, cfg["validation"]["knee_fault"], smk.output.figure, start_s=v.t0_s + cfg["settle_s"] + 2.0, seconds=4.0)
log(f"{len(rows)} validation rows")
