"""Rule physics_sensitivity: every assumed parameter at physics.sensitivity.factors on one gait, short runs."""

from pathlib import Path

import pandas as pd

from cpg.physics.evaluate import settings_from_config
from cpg.physics.gaits import load_gait
from cpg.physics.recording import record_physics
from cpg.physics.sensitivity import recording_name, recording_sample, sensitivity
from cpg.pipeline import setup
from cpg.record import run_metadata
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
folder = Path(smk.output.recordings)
folder.mkdir(parents=True, exist_ok=True)
for k in recording_sample(rows, sens["record"]):
    row = rows[k]
    meta = run_metadata("physics", smk.config, extra={"gait": sens["gait"], "frequency_hz": f, "pitch": sens["pitch"],
                                                      "parameter": row["parameter"], "factor": row["factor"],
                                                      **({} if k == 0 else {"value": row["value"]})}, source="physics")
    stem = folder / recording_name(row)
    record_physics(runs[k], f"{stem}.mcap", f"{stem}.rrd", meta)
    log(f"recorded {recording_name(row)} -> {stem}.mcap/.rrd")
runs.clear()
frame = pd.DataFrame(rows)
frame["failed"] = frame["failed"].map(lambda f: ", ".join(f))
Path(smk.output.table).parent.mkdir(parents=True, exist_ok=True)
frame.to_csv(smk.output.table, index=False)
log(f"{len(rows)} runs")
