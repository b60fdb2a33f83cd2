"""Rule physics_gait: one gait through the glued-foot torque analysis and the contact simulation."""

import json
import time
from pathlib import Path

from cpg.physics import Simulator
from cpg.physics.evaluate import evaluate_commands, gait_label, settings_from_config, sim_torque_per_tick, summary
from cpg.physics.gaits import load_gait
from cpg.physics.recording import record_physics
from cpg.physics.render import render_frames, write_gif
from cpg.pipeline import setup
from cpg.plots.physics import plot_run, plot_torque_period
from cpg.record import run_metadata
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
gait, f = smk.wildcards.gait, float(smk.params.frequency_hz)
label = gait_label(gait)
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
video = cfg["video"]
sim = Simulator(geo, servos, settings_from_config(cfg), render_size=(video["width"], video["height"]))
commands = load_gait(cfg["commands"], smk.params.path, f, cfg["duration_s"])
start = time.perf_counter()
run = evaluate_commands(sim, commands, f, geo, servos, cfg)
wall = time.perf_counter() - start
log(f"{label}: {commands.duration_s:g} s simulated in {wall:.2f} s; {run.metrics['speed_m_s']:.3f} m/s "
    f"(ideal {run.metrics['ideal_speed_m_s']:.3f}), slip {run.metrics['slip_per_m']:.3f} per m, verdict {run.verdict}")
Path(smk.output.summary).write_text(json.dumps(summary(run, gait, f), indent=1, sort_keys=True))

plot_torque_period(run.glued, servos, run.period_ticks, label, smk.output.torques, sim_torque=sim_torque_per_tick(run))
plot_run(run.trajectory, label, smk.output.run)
frames = render_frames(sim, run.trajectory, start_s=commands.t0_s + cfg["settle_s"], seconds=video["seconds"],
                       fps=video["fps"], playback=video["playback"], width=video["width"], height=video["height"],
                       title=label)
write_gif(frames, smk.output.video, video["fps"])
meta = run_metadata("physics", smk.config, None, {"gait": gait, "frequency_hz": f, "friction": cfg["model"]["friction"],
                                                  "pitch": cfg["model"]["pitch"]}, source="physics")
record_physics(run.trajectory, smk.output.mcap, smk.output.rrd, meta)
log(f"{len(frames)} frames, recording written")
