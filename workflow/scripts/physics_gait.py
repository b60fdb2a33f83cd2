"""Rule physics_gait: one gait in one reading of the pole: torque analysis, the verdict run, the disturbance baseline
(the runs, video and recordings: cpg.physics.gait_run)."""

import json
from pathlib import Path

from cpg.physics.evaluate import sim_torque_per_tick, summary
from cpg.physics.gait_run import disturbances, gait_run, video_and_recording
from cpg.pipeline import setup
from cpg.plots.physics import plot_run, plot_torque_period
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, out = smk.config["physics"], smk.output
gait, pitch, f = smk.wildcards.gait, smk.wildcards.pitch, float(smk.params.frequency_hz)
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
g = gait_run(smk.config, gait, pitch, f, smk.params.path, geo, servos, log)
Path(out.summary).write_text(json.dumps(summary(g.run, gait, f, pitch), indent=1, sort_keys=True))

plot_torque_period(g.run.glued, servos, g.run.period_ticks, g.label, out.torques, sim_torque=sim_torque_per_tick(g.run))
plot_run(g.run.trajectory, g.label, out.run)
video_and_recording(g, smk.config, out.video, out.mcap, out.rrd, log)
result = disturbances(g, geo, servos, smk.config, Path(out.disturbance_recordings), log)
Path(out.disturbance).write_text(json.dumps(result, indent=1))
