"""Rule physics_sensitivity: every assumed parameter at physics.sensitivity.factors on one gait, short runs
(the runs: cpg.physics.sensitivity; the recorded sample: cpg.physics.gait_run.record_sensitivity_sample)."""

from pathlib import Path

import pandas as pd

from cpg.physics.evaluate import settings_from_config
from cpg.physics.gait_run import record_sensitivity_sample
from cpg.physics.gaits import load_gait
from cpg.physics.sensitivity import sensitivity
from cpg.pipeline import setup
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
sens = cfg["sensitivity"]
f = float(smk.params.frequency_hz)
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
commands = load_gait(cfg["commands"], smk.params.path, f, sens["duration_s"])
runs = []
rows = sensitivity(geo, servos, settings_from_config(cfg, pitch=sens["pitch"]), commands, f, cfg,
                   factors=sens["factors"], progress=lambda row: log(f"{row['parameter']} x{row['factor']:g}: {row}"),
                   on_run=lambda row, traj: runs.append(traj))
record_sensitivity_sample(rows, runs, smk.config, f, Path(smk.output.recordings), log)
runs.clear()
frame = pd.DataFrame(rows)
frame["failed"] = frame["failed"].map(lambda f: ", ".join(f))
Path(smk.output.table).parent.mkdir(parents=True, exist_ok=True)
frame.to_csv(smk.output.table, index=False)
log(f"{len(rows)} runs")
