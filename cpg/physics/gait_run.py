"""The runs of rule physics_gait (docs/physics.md): one gait in one reading of the pole. `gait_run` loads the gait's
commands and runs the verdict run (torque analysis included); `video_and_recording` renders its GIF and records it;
`disturbances` runs the disturbance baseline and records its sample. The workflow script writes the summary and
draws the figures (`cpg.plots.physics`, a layer above). `record_sensitivity_sample` records rule
physics_sensitivity's sample of its short runs."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from cpg.physics.disturbance import disturbance_baseline, recording_name, scenario_duration_s
from cpg.physics.evaluate import evaluate_commands, gait_label, json_ready, run_duration_s, settings_from_config
from cpg.physics.gaits import load_gait
from cpg.physics.model import PhysicsSettings
from cpg.physics.recording import record_physics
from cpg.physics.render import render_frames, write_gif
from cpg.physics.sensitivity import recording_name as sensitivity_recording_name
from cpg.physics.sensitivity import recording_sample
from cpg.physics.simulate import Commands, Simulator
from cpg.record import run_metadata

Log = Callable[[str], None]


@dataclass(frozen=True)
class GaitRun:
    """One gait's verdict run: its name, reading and frequency, the figure label, the simulator and settings, the
    whole commands (long enough for the disturbance scenarios too) and the evaluated run."""

    gait: str
    pitch: str
    frequency_hz: float
    label: str
    sim: Simulator
    settings: PhysicsSettings
    commands: Commands
    run: Any


def gait_run(config: Mapping, gait: str, pitch: str, frequency_hz: float, path: str, geo, servos, log: Log) -> GaitRun:
    """Load `gait` (`path`, as physics.commands says) and run its verdict run in reading `pitch`."""
    cfg, f = config["physics"], frequency_hz
    label = f"{gait_label(gait)}, pitch {pitch}"
    video = cfg["video"]
    settings = settings_from_config(cfg, pitch=pitch)
    sim = Simulator(geo, servos, settings, render_size=(video["width"], video["height"]))
    duration = max(run_duration_s(cfg, f), scenario_duration_s(cfg["disturbance"], f))
    commands = load_gait(cfg["commands"], path, f, duration)
    start = time.perf_counter()
    run = evaluate_commands(sim, Commands(commands.angles_deg[: int(round(run_duration_s(cfg, f) / commands.tick_s))],
                                          commands.tick_s, commands.t0_s), f, geo, servos, cfg)
    wall = time.perf_counter() - start
    m = run.metrics
    log(f"{label}: {run.trajectory.t_s[-1] - commands.t0_s:g} s simulated in {wall:.2f} s; {m['speed_m_s']:.3f} m/s "
        f"(ideal {m['ideal_speed_m_s']:.3f}), flight {100 * m['flight']:.1f} % (need {100 * m['flight_need']:.1f} %), "
        f"slip {m['slip_per_m']:.3f} per m, fell at {m['fell_at_s']}, verdict {run.verdict}")
    return GaitRun(gait, pitch, f, label, sim, settings, commands, run)


def video_and_recording(g: GaitRun, config: Mapping, gif: str, mcap: str, rrd: str, log: Log) -> None:
    """The verdict run's GIF (physics.video, after the settling) and its MCAP + .rrd recording."""
    cfg = config["physics"]
    video = cfg["video"]
    frames = render_frames(g.sim, g.run.trajectory, start_s=g.commands.t0_s + cfg["settle_s"], seconds=video["seconds"],
                           fps=video["fps"], playback=video["playback"], width=video["width"], height=video["height"],
                           title=g.label)
    write_gif(frames, gif, video["fps"])
    meta = run_metadata("physics", config, None, {"gait": g.gait, "frequency_hz": g.frequency_hz, "friction": cfg["model"]["friction"],
                                                  "pitch": g.pitch}, source="physics")
    record_physics(g.run.trajectory, mcap, rrd, meta)
    log(f"{len(frames)} frames, recording written")


def disturbances(g: GaitRun, geo, servos, config: Mapping, folder: Path, log: Log) -> dict:
    """The disturbance baseline of the gait (physics.disturbance), its recorded sample written to `folder`; returns
    the disturbance JSON's content."""
    cfg = config["physics"]
    dist_cfg = cfg["disturbance"]
    result, recorded = disturbance_baseline(geo, servos, g.settings, g.commands, dist_cfg, g.frequency_hz, settle_s=cfg["settle_s"], log=log,
                                            fall_hip_height_m=cfg["fall_hip_height_m"], fall_pitch_rad=float(np.radians(cfg["fall_pitch_deg"])))
    folder.mkdir(parents=True, exist_ok=True)
    for name, row, traj in recorded:
        scenario_meta = run_metadata("physics", config, extra={"gait": g.gait, "frequency_hz": g.frequency_hz, "pitch": g.pitch,
                                                                "scenario": name, "survived": row["survived"]},
                                     source="physics", seed=dist_cfg["seed"])
        record_physics(traj, f"{folder / recording_name(name)}.mcap", f"{folder / recording_name(name)}.rrd", scenario_meta)
        log(f"recorded scenario {name!r} -> {folder / recording_name(name)}.mcap/.rrd")
    return json_ready({"gait": g.gait, "pitch": g.pitch, "frequency_hz": g.frequency_hz, **result})


def record_sensitivity_sample(rows, runs, config: Mapping, frequency_hz: float, folder: Path, log: Log) -> None:
    """Record (MCAP + .rrd in `folder`) the runs `physics.sensitivity.record` picks of the sensitivity's rows."""
    sens = config["physics"]["sensitivity"]
    folder.mkdir(parents=True, exist_ok=True)
    for k in recording_sample(rows, sens["record"]):
        row = rows[k]
        meta = run_metadata("physics", config, extra={"gait": sens["gait"], "frequency_hz": frequency_hz, "pitch": sens["pitch"],
                                                      "parameter": row["parameter"], "factor": row["factor"],
                                                      **({} if k == 0 else {"value": row["value"]})}, source="physics")
        stem = folder / sensitivity_recording_name(row)
        record_physics(runs[k], f"{stem}.mcap", f"{stem}.rrd", meta)
        log(f"recorded {sensitivity_recording_name(row)} -> {stem}.mcap/.rrd")
