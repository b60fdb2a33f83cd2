"""Rule closed_loop_response: the phase-response curve (item 4), the speed change through the drive (item 5) and the
same push open and closed loop as videos."""

import json
from dataclasses import replace
from pathlib import Path

from cpg.model.controller import load_controller
from cpg.physics.evaluate import json_ready
from cpg.physics.recording import record_physics
from cpg.physics.render import render_frames, write_gif
from cpg.pipeline import setup
from cpg.plots.closed_loop import plot_drive, plot_prc
from cpg.protocols.closed_loop import drive_response, phase_response, plant_from_config, same_push_runs, zero_feedback
from cpg.record import run_metadata

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, base, pitch, v = smk.config["closed_loop"], smk.wildcards.base, smk.wildcards.pitch, smk.config["physics"]["video"]
f = float(smk.params.frequency_hz)
closed, open_ = load_controller(smk.input.controller), load_controller(smk.params.path)
plant = replace(plant_from_config(smk.config["physics"], cfg, pitch, smk.input.geometry, smk.input.servos),
                render_size=(v["width"], v["height"]))
sim = plant.simulator()
Path(smk.output.recordings).mkdir(parents=True, exist_ok=True)
prc = {"closed loop": phase_response(plant, closed, f, cfg["prc"]), "open loop": phase_response(plant, open_, f, cfg["prc"])}
plot_prc(prc, f"{base}, pitch {pitch}: phase response", smk.output.prc_figure)
zero = zero_feedback(cfg, base, open_, smk.params.path)  # the open loop with the drive input
drive = drive_response(plant, closed, (cfg["bases"][base].get("drive") or {}).get("levels"), cfg["drive"], zero)
plot_drive(drive["map"], drive["run"], smk.output.drive_figure, drive.get("zero_feedback_run"))
push_at = cfg["prc"]["push_after_s"]
for label, run in same_push_runs(plant, {"open": open_, "closed": closed}, cfg["prc"], v["seconds"]).items():
    frames = render_frames(sim, run.trajectory, start_s=max(0.0, push_at - 1.0), seconds=v["seconds"], fps=v["fps"],
                           playback=v["playback"], width=v["width"], height=v["height"],
                           title=f"{label} loop, {cfg['prc']['push_n_s']:g} N s at {push_at:g} s")
    write_gif(frames, smk.output[f"video_{label}"], v["fps"])
    meta = run_metadata("closed_loop", smk.config, None, {"base": base, "pitch": pitch, "loop": label}, source="physics")
    record_physics(run.trajectory, *(Path(smk.output.recordings) / f"push_{label}.{x}" for x in ("mcap", "rrd")), meta, closed_loop=run)
out = {"base": base, "pitch": pitch, "frequency_hz": f, "prc": prc, "drive": drive if drive["map"] else None}
Path(smk.output.result).write_text(json.dumps(json_ready(out), indent=1))
log(f"prc: {prc['closed loop']}; drive: {drive['run'].get('segments')}")
