"""Rule closed_loop_response: the phase-response curve (item 4) and the speed change through the drive (item 5)."""

import json
from pathlib import Path

from cpg.model.controller import load_controller
from cpg.physics.evaluate import json_ready
from cpg.pipeline import setup
from cpg.plots.closed_loop import plot_drive, plot_prc
from cpg.protocols.closed_loop import drive_map, phase_response, plant_from_config, speed_change

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, base, pitch = smk.config["closed_loop"], smk.wildcards.base, smk.wildcards.pitch
f = float(smk.params.frequency_hz)
closed, open_ = load_controller(smk.input.controller), load_controller(smk.params.path)
plant = plant_from_config(smk.config["physics"], cfg, pitch, smk.input.geometry, smk.input.servos)
sim, sensors = plant.simulator(), plant.sensor_settings()
prc = {"closed loop": phase_response(sim, closed, f, cfg["prc"], sensors),
       "open loop": phase_response(sim, open_, f, cfg["prc"], sensors)}
plot_prc(prc, f"{base}, pitch {pitch}: phase response", smk.output.prc_figure)
out = {"base": base, "pitch": pitch, "frequency_hz": f, "prc": prc, "drive": None}
levels = (cfg["bases"][base].get("drive") or {}).get("levels")
if levels:
    d = cfg["drive"]
    mapping = drive_map(closed, levels, d["map_ticks"])
    run = speed_change(sim, closed, mapping, d["targets_hz"], d["segment_s"], d["tolerance"], sensors)
    out["drive"] = {"map": mapping, "run": run}
    plot_drive(mapping, run, smk.output.drive_figure)
    log(f"drive: {run['segments']}, fell at {run['fell_at_s']}")
else:
    plot_drive([], {"stride_end_s": [], "stride_hz": [], "segments": [], "segment_s": 1.0}, smk.output.drive_figure)
Path(smk.output.result).write_text(json.dumps(json_ready(out), indent=1))
log(f"prc: {prc['closed loop']}")
