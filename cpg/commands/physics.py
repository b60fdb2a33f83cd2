"""`cpg physics CONTROLLER --out DIR [--pitch locked|free] [--duration S]`: does this controller walk?

Runs a controller file (docs/controller.md) tick by tick into the contact model of the RedBot
on its pole (docs/physics.md), exactly as the pipeline's physics stage judges its gaits
(`cpg.physics.evaluate.evaluate_commands`), and writes into DIR:

- ``verdict.json``: the verdict, the gait metrics and the glued-foot servo margins (the
  pipeline's physics summary), plus the controller, its sha256 and where the frequency came from;
- ``physics.gif``: the side view of the run after the settling (the config's ``physics.video``);
- ``physics.mcap`` and ``physics.rrd``: the recordings (`cpg.physics.recording`), or where
  ``--mcap`` / ``--rrd`` say, none with ``--no-record``.

A controller with sensor inputs (format version 2, docs/controller.md) runs closed loop
(`cpg.physics.closed_loop.run_closed_loop`): each tick it hears the robot's foot switches and
potentiometer angles read from the contact model (``--adc-noise`` counts of noise, seeded
``--sensor-seed``) and the tonic ``--drive`` level; the verdict JSON says ``"loop": "closed"``
with the sensor settings, and the recordings add the sensor levels, input currents and spikes.
The verdict is measured on the closed loop's commands replayed open loop, the same
trajectory bit for bit (tests/test_physics_closed_loop.py).

The model, verdict thresholds, geometry and servo tables are the config's ``physics`` section
(``--config``, default config/config.yaml). The verdict counts strides per period, so it needs
the gait's frequency: ``--frequency``, else the controller's ``provenance.frequency_hz`` (the
pipeline writes it), else measured from the left hip's commands (upward mean crossings).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from cpg.commands.common import (Progress, add_output_argument, add_recording_arguments, make_output_dir,
                                 output_dir, positive_hz, positive_seconds, recordings)
from cpg.errors import UsageError, UserError

NAME = "physics"
HELP = "run a controller in the contact model of the robot on its pole; write its verdict, video and recordings"
PITCHES = ("locked", "free")
#: Longest run (s): the pipeline's validation runs 60 s; an hour is a unit slip (ms for s).
MAX_DURATION_S = 3600.0
#: --adc-noise above this many counts (of 1023) is no longer a potentiometer's noise (the hw plant's bound too)
MAX_ADC_NOISE = 100.0
#: a closed-loop run stops this long after a fall, as `cpg.physics.evaluate.evaluate_commands` stops its replay
STOP_AFTER_FALL_S = 1.0


def add_arguments(parser) -> None:
    parser.add_argument("controller", help="controller file (docs/controller.md)")
    add_output_argument(parser)
    parser.add_argument("--pitch", choices=PITCHES, default="locked",
                        help="the pole's reading (docs/physics.md): locked holds the hips' pitch, free lets the robot "
                             "fall over in the sagittal plane (default locked)")
    parser.add_argument("--duration", type=positive_seconds, default=None, metavar="S",
                        help="simulated time in s (default: the config's physics.settle_s + "
                             "physics.verdict.min_strides periods, the pipeline's verdict run)")
    parser.add_argument("--frequency", type=positive_hz, default=None, metavar="HZ",
                        help="the gait's frequency in Hz for the verdict (default: the controller's "
                             "provenance.frequency_hz, else measured from its hip commands)")
    parser.add_argument("--config", default=None, metavar="FILE",
                        help="config file whose physics section sets the model and verdict (default config/config.yaml)")
    parser.add_argument("--adc-noise", type=_adc_noise, default=0.5, metavar="COUNTS",
                        help="closed loop: the potentiometers' Gaussian noise in ADC counts (default 0.5)")
    parser.add_argument("--sensor-seed", type=_seed, default=0, metavar="N",
                        help="closed loop: the seed of the sensor noise (default 0)")
    parser.add_argument("--drive", type=_finite, default=None, metavar="LEVEL",
                        help="closed loop: the tonic drive input's level (default: no drive reading)")
    parser.add_argument("--no-video", action="store_true", help="write no physics.gif (rendering needs an EGL/OSMesa GL)")
    add_recording_arguments(parser)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _adc_noise(text: str) -> float:
    value = _finite(text)
    if not 0.0 <= value <= MAX_ADC_NOISE:
        raise argparse.ArgumentTypeError(f"must be 0 .. {MAX_ADC_NOISE:g} ADC counts, got {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def _config(path: str | None) -> tuple[dict, Path]:
    """The config's physics section and the project directory its relative paths start from.

    Default: config/config.yaml of the current directory, else of the checkout this package runs
    from (an editable install), so the command works from any directory of a clone.
    """
    from cpg.io.config import DEFAULT_CONFIG
    from cpg.protocols.config import load_config  # the schema and the cross checks

    if path:
        file = Path(path)
        if not file.is_file():
            raise UsageError(f"--config: {file} is not a file")
    else:
        checkout = Path(__file__).resolve().parents[2]
        file = next((f for f in (Path(DEFAULT_CONFIG), checkout / DEFAULT_CONFIG) if f.is_file()), None)
        if file is None:
            raise UsageError(f"--config: no {DEFAULT_CONFIG} here or in {checkout}; give the config file")
    # the pipeline's paths are relative to the project directory (the config file's parent's parent)
    return load_config(file)["physics"], file.resolve().parent.parent


def _data_file(cfg: dict, key: str, project: Path) -> Path:
    path = Path(cfg[key])
    for candidate in (path, project / path):
        if candidate.is_file():
            return candidate
    raise UserError(f"physics.{key}: {path} is not a file (neither here nor in {project})")


def measured_frequency_hz(angles_deg: np.ndarray, tick_s: float) -> float | None:
    """The frequency of a periodic command (upward crossings of its mean, linearly interpolated); None if < 2."""
    x = np.asarray(angles_deg, dtype=np.float64)
    x = x - x.mean()
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    if len(up) < 2:
        return None
    t = (up + (-x[up]) / (x[up + 1] - x[up])) * tick_s
    return float((len(t) - 1) / (t[-1] - t[0]))


def _given_frequency(args, ctl) -> tuple[float | None, str]:
    if args.frequency is not None:
        return args.frequency, "--frequency"
    given = (ctl.provenance or {}).get("frequency_hz")
    if isinstance(given, (int, float)) and not isinstance(given, bool) and np.isfinite(given) and given > 0:
        return float(given), "controller provenance.frequency_hz"
    return None, ""


def run(args) -> int:
    from cpg.model.controller import load_controller

    out = output_dir(args.out)
    recs = recordings(args, out, NAME)
    if args.duration is not None and args.duration > MAX_DURATION_S:
        raise UsageError(f"--duration {args.duration:g} s is longer than {MAX_DURATION_S:g} s; is it in ms?")
    cfg, project = _config(args.config)
    geometry, servo_table = _data_file(cfg, "geometry", project), _data_file(cfg, "servos", project)
    ctl = load_controller(args.controller)
    closed = ctl.inputs is not None
    if not closed and (args.drive is not None):
        raise UsageError(f"--drive: {args.controller} has no sensor inputs (it runs open loop and has no drive input)")

    import os

    os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering without a display (as cpg.physics does)
    from cpg.physics import Commands, Simulator
    from cpg.physics.closed_loop import run_closed_loop
    from cpg.physics.sensors import SensorSettings
    from cpg.physics.evaluate import evaluate_commands, run_duration_s, settings_from_config, summary
    from cpg.physics.gaits import controller_commands
    from cpg.robot import JOINTS, load_geometry, load_servos

    geo, servos = load_geometry(geometry), load_servos(servo_table, cfg["supply_v"])
    video = cfg["video"]
    settings = settings_from_config(cfg, pitch=args.pitch)
    frequency, source = _given_frequency(args, ctl)
    if frequency is not None and args.duration is not None and args.duration < cfg["settle_s"] + 1.0 / frequency - 1e-9:
        raise UsageError(f"--duration {args.duration:g} s: the verdict measures after the settling (physics.settle_s "
                         f"= {cfg['settle_s']:g} s) over at least one period ({1 / frequency:.3g} s at "
                         f"{frequency:.4g} Hz); give at least {cfg['settle_s'] + 1.0 / frequency:.3g} s")
    # without a given frequency it is measured on the commands: on --duration, else on 10 s of them
    duration = args.duration or (run_duration_s(cfg, frequency) if frequency else 10.0)
    sim = Simulator(geo, servos, settings, render_size=(video["width"], video["height"]))
    sensors = SensorSettings(adc_noise_counts=args.adc_noise, seed=args.sensor_seed)

    def run_controller(seconds: float):
        """The controller's commands for `seconds`: its ticks (open loop), or its closed-loop run in the model."""
        if not closed:
            return controller_commands(args.controller, seconds), None
        loop = run_closed_loop(sim, ctl, duration_s=seconds, sensors=sensors, drive=args.drive,
                               fall_hip_height_m=cfg["fall_hip_height_m"], fall_pitch_rad=np.radians(cfg["fall_pitch_deg"]),
                               stop_after_fall_s=STOP_AFTER_FALL_S)
        # after a fall the run stopped: the verdict's commands hold the last one to the end (never simulated)
        n = int(round(seconds / ctl.servo_tick_s))
        held = np.concatenate([loop.commands.angles_deg, np.repeat(loop.commands.angles_deg[-1:], n - loop.ticks, axis=0)])
        return Commands(held, loop.commands.tick_s, t0_s=loop.commands.t0_s), loop

    loop_kind = "closed loop" if closed else "controller"
    with Progress.status(f"{ctl.name}: running the {loop_kind} for {duration:g} s"):
        commands, loop = run_controller(duration)
    if frequency is None:
        frequency = measured_frequency_hz(commands.angles_deg[:, JOINTS.index("left_hip")], commands.tick_s)
        if frequency is None:
            raise UserError(f"{args.controller}: its left hip's commands do not oscillate over {duration:g} s, so "
                            "the gait has no frequency; give --frequency HZ (or a longer --duration)")
        source = "measured from the left hip's commands"
        if args.duration is None:  # the verdict run: settling + min_strides periods of the measured frequency
            duration = run_duration_s(cfg, frequency)
            with Progress.status(f"{ctl.name}: running the {loop_kind} for {duration:g} s"):
                commands, loop = run_controller(duration)
    shortest = cfg["settle_s"] + 1.0 / frequency  # the verdict measures after the settling, over whole periods
    if duration < shortest - 1e-9:
        raise UsageError(f"--duration {duration:g} s: the verdict measures after the settling (physics.settle_s = "
                         f"{cfg['settle_s']:g} s) over at least one period ({1 / frequency:.3g} s at {frequency:.4g} Hz); "
                         f"give at least {shortest:.3g} s")
    make_output_dir(out)
    with Progress.status(f"{ctl.name}: {duration:g} s in the contact model, pitch {args.pitch}"):
        result = evaluate_commands(sim, commands, frequency, geo, servos, cfg)
    if loop is not None and not np.array_equal(result.trajectory.qpos, loop.trajectory.qpos):
        raise UserError(f"{ctl.name}: the closed loop's commands replayed open loop gave another trajectory (a bug: please report it)")
    verdict = summary(result, ctl.name, frequency, args.pitch)
    verdict.update({"controller": str(args.controller), "controller_sha256": _sha256(args.controller),
                    "frequency_source": source, "loop": "closed" if closed else "open"})
    if closed:
        verdict["closed_loop"] = {"inputs": [i.name for i in ctl.inputs.sensors], "delay_ticks": ctl.inputs.delay_ticks,
                                  "adc_noise_counts": sensors.adc_noise_counts, "sensor_seed": sensors.seed,
                                  "switch_threshold_n": sensors.switch_threshold_n, "drive": args.drive}
    outputs = [out / "physics.gif", out / "verdict.json", *recs.paths()]
    before = {path: _stamp(path) for path in outputs}
    try:
        written = _write_outputs(args, out, recs, sim, result, commands, cfg, verdict, ctl.name, frequency, duration, loop)
    except BaseException:
        for path, stamp in before.items():  # what this run half-wrote goes; an older file left alone stays
            if _stamp(path) != stamp:
                path.unlink(missing_ok=True)
        raise
    v, m = result.verdict, result.metrics
    failed = f" (failed: {', '.join(v['failed'])})" if v["failed"] else ""
    print(f"{ctl.name} ({verdict['loop']} loop), pitch {args.pitch}, {frequency:.4g} Hz ({source}): walks {v['walks']}{failed}; "
          f"{m['speed_m_s']:.3f} m/s (ideal {m['ideal_speed_m_s']:.3f}), fell at {m['fell_at_s']}; "
          f"wrote {', '.join(map(str, written))}")
    return 0


def _write_outputs(args, out, recs, sim, result, commands, cfg, verdict, name, frequency, duration, loop=None) -> list[Path]:
    """physics.gif, the recordings, then verdict.json (it appears only when the others are complete)."""
    from cpg.io.csv import atomic_path
    from cpg.physics.recording import record_physics
    from cpg.record import run_metadata

    video = cfg["video"]
    written = []
    if not args.no_video:
        from cpg.physics.render import render_frames, write_gif

        with Progress.status(f"{name}: rendering physics.gif"):
            frames = render_frames(sim, result.trajectory, start_s=commands.t0_s + min(cfg["settle_s"], duration / 2),
                                   seconds=video["seconds"], fps=video["fps"], playback=video["playback"],
                                   width=video["width"], height=video["height"], title=f"{name}, pitch {args.pitch}")
            with atomic_path(out / "physics.gif", "physics video") as tmp:
                gif = tmp.with_suffix(".gif")  # PIL picks the format by the suffix
                try:
                    write_gif(frames, gif, video["fps"])
                    gif.replace(tmp)
                finally:
                    gif.unlink(missing_ok=True)
        written.append(out / "physics.gif")
    if recs.any:
        meta = run_metadata("physics", None, None, {"controller": str(args.controller),
                                                    "controller_sha256": verdict["controller_sha256"],
                                                    "frequency_hz": frequency, "pitch": args.pitch,
                                                    "friction": cfg["model"]["friction"], "loop": verdict["loop"]},
                            source="physics")
        with Progress.status(f"{name}: writing {', '.join(p.name for p in recs.paths())}"):
            record_physics(result.trajectory, recs.mcap, recs.rrd, meta, closed_loop=loop)
        written += recs.paths()
    with atomic_path(out / "verdict.json", "physics verdict") as tmp:
        tmp.write_text(json.dumps(verdict, indent=1, sort_keys=True) + "\n")
    written.insert(0, out / "verdict.json")
    return written


def _sha256(path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _stamp(path: Path):
    try:
        st = path.stat()
        return (st.st_ino, st.st_mtime_ns, st.st_size)
    except OSError:
        return None
