"""Rule physics_gait: one gait in one reading of the pole: torque analysis, the verdict run, the disturbance baseline."""

import json
import time
from pathlib import Path

from cpg.physics import Commands, Simulator
from cpg.physics.disturbance import disturbance_baseline, recording_name, scenario_duration_s
from cpg.physics.evaluate import (evaluate_commands, gait_label, json_ready, run_duration_s, settings_from_config,
                                  sim_torque_per_tick, summary)
from cpg.physics.gaits import load_gait
from cpg.physics.recording import record_physics
from cpg.physics.render import render_frames, write_gif
from cpg.pipeline import setup
from cpg.plots.physics import plot_run, plot_torque_period
from cpg.record import run_metadata
from cpg.robot import load_geometry, load_servos

import numpy as np

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
gait, pitch, f = smk.wildcards.gait, smk.wildcards.pitch, float(smk.params.frequency_hz)
label = f"{gait_label(gait)}, pitch {pitch}"
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
video = cfg["video"]
settings = settings_from_config(cfg, pitch=pitch)
sim = Simulator(geo, servos, settings, render_size=(video["width"], video["height"]))
dist_cfg = cfg["disturbance"]
duration = max(run_duration_s(cfg, f), scenario_duration_s(dist_cfg, f))
commands = load_gait(cfg["commands"], smk.params.path, f, duration)
start = time.perf_counter()
run = evaluate_commands(sim, Commands(commands.angles_deg[: int(round(run_duration_s(cfg, f) / commands.tick_s))],
                                      commands.tick_s, commands.t0_s), f, geo, servos, cfg)
wall = time.perf_counter() - start
m = run.metrics
log(f"{label}: {run.trajectory.t_s[-1] - commands.t0_s:g} s simulated in {wall:.2f} s; {m['speed_m_s']:.3f} m/s "
    f"(ideal {m['ideal_speed_m_s']:.3f}), flight {100 * m['flight']:.1f} % (need {100 * m['flight_need']:.1f} %), "
    f"slip {m['slip_per_m']:.3f} per m, fell at {m['fell_at_s']}, verdict {run.verdict}")
Path(smk.output.summary).write_text(json.dumps(summary(run, gait, f, pitch), indent=1, sort_keys=True))

plot_torque_period(run.glued, servos, run.period_ticks, label, smk.output.torques, sim_torque=sim_torque_per_tick(run))
plot_run(run.trajectory, label, smk.output.run)
frames = render_frames(sim, run.trajectory, start_s=commands.t0_s + cfg["settle_s"], seconds=video["seconds"],
                       fps=video["fps"], playback=video["playback"], width=video["width"], height=video["height"],
                       title=label)
write_gif(frames, smk.output.video, video["fps"])
meta = run_metadata("physics", smk.config, None, {"gait": gait, "frequency_hz": f, "friction": cfg["model"]["friction"],
                                                  "pitch": pitch}, source="physics")
record_physics(run.trajectory, smk.output.mcap, smk.output.rrd, meta)
log(f"{len(frames)} frames, recording written")

result, recorded = disturbance_baseline(geo, servos, settings, commands, dist_cfg, f, settle_s=cfg["settle_s"], log=log,
                                        fall_hip_height_m=cfg["fall_hip_height_m"], fall_pitch_rad=float(np.radians(cfg["fall_pitch_deg"])))
folder = Path(smk.output.disturbance_recordings)
folder.mkdir(parents=True, exist_ok=True)
for name, row, traj in recorded:
    scenario_meta = run_metadata("physics", smk.config, extra={"gait": gait, "frequency_hz": f, "pitch": pitch,
                                                                     "scenario": name, "survived": row["survived"]},
                                 source="physics", seed=dist_cfg["seed"])
    record_physics(traj, f"{folder / recording_name(name)}.mcap", f"{folder / recording_name(name)}.rrd", scenario_meta)
    log(f"recorded scenario {name!r} -> {folder / recording_name(name)}.mcap/.rrd")
Path(smk.output.disturbance).write_text(json.dumps(json_ready({"gait": gait, "pitch": pitch, "frequency_hz": f, **result}), indent=1))
