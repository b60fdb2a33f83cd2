"""`cpg hw ...`: runs on the RedBot or a virtual one over the serial link (docs/hardware.md).

  cpg hw virtual [--qemu] [--plant servo|physics] [--miscale JOINT:CMD:REACHED]  start a virtual robot, print its port
  cpg hw run --port PORT|virtual|qemu --mode table|cpg PLAN --duration S --out DIR
  cpg hw calibrate --port ... --out DIR            sweep the joints, fit gain/offset, write calibration.yaml
  cpg hw compare SIM.mcap RUN_DIR [--out DIR]      plan vs measured: deviation, lag, jitter, lost samples
  cpg hw compare SIM.mcap RUN_DIR --physics PHYS.mcap  ... and plan vs physics vs robot by the standard topics
  cpg hw finalise RUN_DIR                          rebuild the recordings from the journal after an abrupt end
"""

from __future__ import annotations

import contextlib
import json
import time
from pathlib import Path

from ..errors import UsageError, UserError
from .common import (Progress, add_number_format_argument, add_output_argument, add_renamed_argument, make_output_dir,
                     nonnegative_seconds, output_dir, positive_seconds)

NAME = "hw"
HELP = "run controllers on the RedBot or a virtual one over the serial link, record and compare the runs"
#: Longest run (s): a day of 20 ms ticks; anything longer is a unit slip (ms for s).
MAX_RUN_S = 86400.0
#: Serial speeds a UART (and pyserial) can be set to; 0 or 1e9 is a typo.
BAUD_RANGE = (1200, 4_000_000)


def _number(text: str, lo: float, hi: float, what: str, integer: bool = False):
    """argparse type: a finite number in [lo, hi] (an integer if asked)."""
    import argparse
    import math

    try:
        value = int(text) if integer else float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if integer else 'a number'}") from None
    if not (math.isfinite(value) and lo <= value <= hi):
        shown = (str(int(lo)), str(int(hi))) if integer else (f"{lo:g}", f"{hi:g}")
        raise argparse.ArgumentTypeError(f"{what} must lie within {shown[0]} .. {shown[1]}, got {text!r}")
    return value


def _baud(text: str) -> int:
    return _number(text, *BAUD_RANGE, "the baud rate", integer=True)


def _run_seconds(text: str) -> float:
    value = positive_seconds(text)
    if value > MAX_RUN_S:
        import argparse

        raise argparse.ArgumentTypeError(f"{text!r} s is longer than a day ({MAX_RUN_S:g} s); is it in ms?")
    return value


def _virtual_options(p) -> None:
    p.add_argument("--servo-lag", type=lambda t: _number(t, 1e-3, 1.0, "--servo-lag"), default=0.03, metavar="S",
                   help="virtual servos' first-order lag, s (default 0.03)")
    p.add_argument("--supply", type=float, choices=(4.8, 6.0), default=6.0, help="virtual servos' supply, V: 4.8 or 6 (table01's speeds)")
    p.add_argument("--cal-error", action="append", default=[], metavar="JOINT:GAIN:OFFSET_DEG",
                   help="virtual robot's calibration error, e.g. left_knee:1.0:20 (repeatable)")
    add_number_format_argument(p, "--core-format", default="fixed",
                               help="number format of the virtual robot's on-chip CPG (cpg firmware export; "
                                    "default fixed)")
    p.add_argument("--qemu-icount", default="shift=5,align=on,sleep=on",
                   help="QEMU -icount option of the qemu robot (default shift=5,align=on,sleep=on)")
    p.add_argument("--accept-error", action="store_true",
                   help="build the on-chip CPG even when its --number-format is further than the export's tolerance "
                        "(1 deg) from float64 (cpg firmware export --accept-error; the error is printed)")
    p.add_argument("--param-set", action="append", default=[], metavar="FILE",
                   help="a further controller the on-chip CPG carries as parameter set 1, 2, ... (LOAD_PARAMS, --retune)")
    p.add_argument("--plant", choices=("servo", "physics"), default="servo",
                   help="the virtual robot's body: servo (the C servo model, default) or physics (the MuJoCo RedBot "
                        "with contact, host build; docs/hardware.md)")
    p.add_argument("--adc-noise", type=lambda t: _number(t, 0.0, 100.0, "--adc-noise"), default=0.5, metavar="COUNTS",
                   help="physics plant: potentiometer noise, ADC counts (standard deviation; default 0.5)")
    p.add_argument("--sensor-delay", type=lambda t: _number(t, 0, 50, "--sensor-delay", integer=True), default=0,
                   metavar="TICKS", help="physics plant: sensor delay in 20 ms ticks (default 0)")
    # one name per concept with `cpg physics` (--sensor-seed, --config); the older spellings still work
    add_renamed_argument(p, "--sensor-seed", "--plant-seed", dest="plant_seed", default=0, metavar="N",
                         type=lambda t: _number(t, 0, 2**32 - 1, "--sensor-seed", integer=True),
                         help="physics plant: seed of the sensor noise (default 0)")
    add_renamed_argument(p, "--config", "--physics-config", dest="physics_config", default=None, metavar="FILE",
                         help="physics plant: config file whose physics section (model, tables, supply) builds the plant, "
                              "as the pipeline's physics runs (default config/config.yaml)")
    p.add_argument("--miscale", metavar="JOINT:COMMANDED:REACHED", default=None,
                   help="physics plant: the servo of JOINT reaches REACHED deg when commanded COMMANDED (flexion scaled "
                        "about straight; Figure 45's knee: right_knee:120:140; cpg.hardware.faults.MiscaledJoint)")


def _port_options(p) -> None:
    p.add_argument("--port", required=True, help="serial device (/dev/ttyUSB0), pyserial URL, or virtual | qemu")
    p.add_argument("--baud", type=_baud, default=115200, help="serial speed (default 115200)")
    p.add_argument("--calibration", metavar="FILE", help="calibration.yaml from `cpg hw calibrate` (sent to the robot before START)")
    p.add_argument("--heartbeat", type=positive_seconds, default=0.2, metavar="S",
                   help="s between heartbeats, below the robot's 0.5 s watchdog (default 0.2)")
    _virtual_options(p)


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="hw_command", metavar="HW_COMMAND")
    sub.required = True
    v = sub.add_parser("virtual", help="start a virtual robot and print its port")
    v.add_argument("--qemu", action="store_true", help="the firmware on a Cortex-M3 under QEMU (else the host build)")
    v.add_argument("--controller", metavar="FILE", help="controller file for the on-chip CPG (else the robot refuses CPG mode)")
    _virtual_options(v)
    r = sub.add_parser("run", help="upload, start, heartbeat, record every sample; Ctrl-C stops the robot first")
    _port_options(r)
    r.add_argument("--mode", required=True, choices=("table", "cpg"),
                   help="table: the robot plays a joint-angle table; cpg: the robot runs the controller on its chip")
    r.add_argument("plan", help="table mode: playback table CSV; cpg mode: controller file")
    r.add_argument("--duration", type=_run_seconds, required=True, metavar="S", help=f"run length in s (at most {MAX_RUN_S:g})")
    r.add_argument("--retune", metavar="SCHEDULE", default="",
                   help="on-line re-tuning (cpg mode, protocol v3): T:drive=X and T:params=K items, comma-separated, "
                        "T in s since START (0: before it); set 0 is the plan's controller, 1.. the --param-set files")
    r.add_argument("--fault-monitor", action="store_true",
                   help="check every sample for a robot fault (stuck foot switch, noisy or open potentiometer, stalled servo: "
                        "cpg.hardware.faults.FaultMonitor) and stop the robot at the first")
    add_output_argument(r)
    c = sub.add_parser("calibrate", help="sweep each joint, fit gain and offset from the ADC, write calibration.yaml")
    _port_options(c)
    add_output_argument(c)
    c.add_argument("--levels", type=lambda t: _number(t, 2, 50, "--levels", integer=True), default=6, metavar="N",
                   help="commanded levels per joint in each sweep, 2 .. 50 (default 6)")
    c.add_argument("--hold", type=lambda t: _number(t, 0.02, 10.0, "--hold"), default=0.5, metavar="S",
                   help="s each level is held (default 0.5)")
    c.add_argument("--settle", type=nonnegative_seconds, default=0.3, metavar="S",
                   help="s at the start of each hold ignored while the servo settles (default 0.3)")
    c.add_argument("--hip-deg", type=float, nargs=2, metavar=("LO", "HI"), default=(-30.0, 30.0),
                   help="hips' sweep range, deg (default -30 30)")
    c.add_argument("--knee-deg", type=float, nargs=2, metavar=("LO", "HI"), default=(110.0, 175.0),
                   help="knees' sweep range, deg (default 110 175)")
    c.add_argument("--no-verify", action="store_true", help="skip the second sweep with the fit applied")
    m = sub.add_parser("compare", help="plan vs measured: per joint RMS/max deviation, lag, jitter, lost samples")
    m.add_argument("sim", help="plan or simulation recording (.mcap with joint angles)")
    m.add_argument("hw", help="hardware run directory (or its run.mcap)")
    m.add_argument("--out", metavar="DIR", help="output directory for compare.json and fig_compare.png (else printed only)")
    m.add_argument("--physics", metavar="MCAP", help="a physics-only run of the same controller (`cpg physics`): also compare "
                   "plan, physics and robot by the standard topics (compare_three.csv/.md, fig_three.png in --out)")
    f = sub.add_parser("finalise", help="write the recordings of a run from its journal (after an abrupt end)")
    f.add_argument("run_dir", help="run directory of `cpg hw run` (holds the journal)")


def _settings(args):
    from ..hardware.protocol import JOINTS
    from ..hardware.virtual import ServoSettings

    gains, offsets = {}, {}
    for spec in args.cal_error:
        parts = spec.split(":")
        if len(parts) != 3 or parts[0] not in JOINTS:
            raise UsageError(f"--cal-error {spec!r}: expected JOINT:GAIN:OFFSET_DEG with JOINT one of {', '.join(JOINTS)}")
        try:
            gains[parts[0]], offsets[parts[0]] = float(parts[1]), float(parts[2])
        except ValueError:
            raise UsageError(f"--cal-error {spec!r}: gain and offset must be numbers") from None
        if not (0.5 <= gains[parts[0]] <= 2.0 and abs(offsets[parts[0]]) <= 45.0):
            raise UsageError(f"--cal-error {spec!r}: gain must lie within 0.5 .. 2 and the offset within +-45 deg")
    return ServoSettings(lag_s=args.servo_lag, supply_v=args.supply, calibration_gain=gains, calibration_offset_deg=offsets)


def _plant(args):
    """The physics plant the options ask for (None for the servo plant)."""
    if args.plant != "physics":
        return None
    from ..hardware.physics_plant import SensorSettings
    from ..hardware.virtual import make_physics_plant
    from .physics import _config

    physics, project = _config(args.physics_config)
    plant = make_physics_plant(SensorSettings(adc_noise_counts=args.adc_noise, delay_ticks=args.sensor_delay,
                                              seed=args.plant_seed), physics=physics, project=project)
    if args.miscale:
        from ..hardware.faults import MiscaledJoint

        joint, commanded, reached = _miscale(args.miscale)
        plant = MiscaledJoint(plant, joint, commanded, reached)
    return plant


def _miscale(spec: str) -> tuple[str, float, float]:
    parts = spec.split(":")
    try:
        return parts[0], float(parts[1]), float(parts[2])
    except (IndexError, ValueError):
        raise UsageError(f"--miscale {spec!r}: expected JOINT:COMMANDED_DEG:REACHED_DEG, e.g. right_knee:120:140") from None


@contextlib.contextmanager
def _robot_port(args, controller=None):
    """(port, virtual robot or None): a device/URL as given, or a virtual robot started for the run."""
    if args.port in ("virtual", "qemu"):
        from ..hardware.virtual import VirtualRobot

        with VirtualRobot("host" if args.port == "virtual" else "m3", _settings(args), controller=controller,
                          core_format=args.number_format, qemu_icount=args.qemu_icount, accept_error=args.accept_error,
                          plant=args.plant, physics_plant=_plant(args),
                          param_sets=tuple(args.param_set) if controller is not None else ()) as robot:
            yield robot.port, robot
    else:
        yield args.port, None


def _run(args) -> int:
    from ..hardware.calibrate import load_calibration
    from ..hardware.link import Link, open_port
    from ..hardware.plan import load_plan
    from ..hardware.faults import FaultMonitor
    from ..hardware.session import parse_retune, run_session
    from ..hardware.virtual import set_id

    out = output_dir(args.out)
    if not 0 < args.heartbeat < 0.5:
        raise UsageError(f"--heartbeat must lie between 0 and the robot's 0.5 s watchdog, got {args.heartbeat!r}")
    calibration = load_calibration(args.calibration) if args.calibration else None
    if (args.retune or args.param_set) and args.mode != "cpg":
        raise UsageError("--retune and --param-set re-tune the on-chip CPG: they need --mode cpg")
    try:
        retune = parse_retune(args.retune, 1 + len(args.param_set))
    except UserError as exc:  # a bad argument: exit status 2
        raise UsageError(str(exc)) from None
    set_ids = [set_id(f) for f in (args.plan, *args.param_set)] if args.mode == "cpg" else []
    plan = load_plan(args.plan, args.mode, args.duration)
    make_output_dir(out)
    (out / "plant.csv").unlink(missing_ok=True)  # an earlier physics run's ground truth never outlives its journal
    with _robot_port(args, args.plan if args.mode == "cpg" else None) as (port, robot):
        with Link(open_port(port, args.baud)) as link:
            outcome = run_session(link, plan, args.duration, args.out, port_name=args.port, calibration=calibration,
                                  heartbeat_s=args.heartbeat, progress=Progress.text(), retune=retune, set_ids=set_ids,
                                  monitor=FaultMonitor() if args.fault_monitor else None)
        if robot is not None and robot.plant_loop is not None:  # the physics plant's ground truth beside the journal
            robot.plant_loop.close()
            robot.plant_loop.write_csv(out / "plant.csv")
            outcome.files.append(str(out / "plant.csv"))
    stopped = "robot stopped" if outcome.robot_stopped else "robot NOT confirmed stopped (its watchdog stops it within 0.5 s)"
    print(f"{outcome.ended}: {outcome.samples} samples, {outcome.lost} lost in {outcome.gaps} gaps; {stopped}; "
          f"wrote {', '.join(outcome.files) or 'the journal only'}")
    if outcome.error:
        raise UserError(outcome.error)
    return 0 if outcome.ended == "duration" else 1


def _calibrate(args) -> int:
    from ..hardware.calibrate import SweepSettings, calibrate
    from ..hardware.link import Link, open_port

    output_dir(args.out)
    if not args.settle < args.hold:
        raise UsageError(f"--settle ({args.settle:g} s) must be shorter than --hold ({args.hold:g} s)")
    from ..hardware.plan import MECHANICAL_RANGE_DEG

    for option, kind, (lo, hi) in (("--hip-deg", "hip", args.hip_deg), ("--knee-deg", "knee", args.knee_deg)):
        stop_lo, stop_hi = MECHANICAL_RANGE_DEG[kind]
        if not stop_lo <= lo < hi <= stop_hi:
            raise UsageError(f"{option} {lo:g} {hi:g}: needs LO < HI inside the {kind}s' mechanical range "
                             f"{stop_lo:g} .. {stop_hi:g} deg")
    sweep = SweepSettings(hip_deg=tuple(args.hip_deg), knee_deg=tuple(args.knee_deg), levels=args.levels,
                          hold_s=args.hold, settle_s=args.settle)
    with _robot_port(args) as (port, _):
        result = calibrate(lambda: Link(open_port(port, args.baud)), Path(args.out), sweep, verify=not args.no_verify,
                           progress=Progress.text())
    for joint, fit in result["joints"].items():
        after = result["error_after_deg"][joint] if result["error_after_deg"] else float("nan")
        print(f"{joint:<11} gain {fit['gain']:.4f} offset {fit['offset_deg']:+.2f} deg; "
              f"error {result['error_before_deg'][joint]:.2f} -> {after:.2f} deg")
    print(f"wrote {Path(args.out) / 'calibration.yaml'} and {Path(args.out) / 'calibration.h'}")
    return 0


def _compare(args) -> int:
    from ..hardware.compare import compare_runs, format_comparison, plot_comparison

    out = output_dir(args.out) if args.out else None
    with Progress.status(f"comparing {args.sim} with {args.hw}"):
        result = compare_runs(args.sim, args.hw)
    print(format_comparison(result))
    if out is not None:
        make_output_dir(out)
        (out / "compare.json").write_text(json.dumps(result.to_dict(), indent=1))
        with Progress.status(f"plotting {out / 'fig_compare.png'}"):
            plot_comparison(args.sim, args.hw, out / "fig_compare.png")
        print(f"wrote {out / 'compare.json'}, {out / 'fig_compare.png'}")
    if args.physics:
        _compare_three(args, out)
    return 0


THREE_TITLE = "one period: plan (commands), physics and robot (measured)"


def _compare_three(args, out) -> None:
    from ..hardware.compare import hip_heights, one_period_runs, three_way, three_way_markdown, write_three_way
    from .physics import _config

    physics, _ = _config(None)
    robot = Path(args.hw) / "run.mcap" if Path(args.hw).is_dir() else Path(args.hw)
    with Progress.status(f"comparing {args.sim}, {args.physics} and {robot}"):
        rows = three_way(args.sim, args.physics, robot, debounce_s=physics["verdict"]["debounce_s"], settle_s=physics["settle_s"],
                         hip_heights=hip_heights(args.physics, robot), fall_hip_height_m=physics["fall_hip_height_m"])
    print(three_way_markdown(rows))
    if out is not None:
        write_three_way(rows, out / "compare_three.csv", out / "compare_three.md")
        from ..plots.one_period import plot_one_period

        plot_one_period(one_period_runs(args.sim, args.physics, robot), out / "fig_three.png", title=THREE_TITLE)
        print(f"wrote {out / 'compare_three.csv'}, {out / 'compare_three.md'}, {out / 'fig_three.png'}")


def _virtual(args) -> int:
    from ..hardware.virtual import VirtualRobot

    if args.param_set and not args.controller:
        raise UsageError("--param-set needs --controller (parameter set 0)")
    with VirtualRobot("m3" if args.qemu else "host", _settings(args), controller=args.controller,
                      core_format=args.number_format, qemu_icount=args.qemu_icount, accept_error=args.accept_error,
                      plant=args.plant, physics_plant=_plant(args), param_sets=tuple(args.param_set)) as robot:
        print(f"port {robot.port}", flush=True)
        try:
            while robot.alive():
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
    return 0


def _sigterm_as_ctrl_c() -> None:
    """SIGTERM (a scheduler, `timeout`, `kill`) ends a run like Ctrl-C: the robot is stopped first."""
    import signal

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)


def run(args) -> int:
    _sigterm_as_ctrl_c()
    if args.hw_command == "finalise":
        from ..hardware.session import finalise

        with Progress.status(f"rebuilding the recordings of {args.run_dir} from its journal"):
            files = finalise(Path(args.run_dir))
        print("wrote " + ", ".join(files))
        return 0
    if args.hw_command in ("run", "calibrate", "virtual") and args.miscale and args.plant != "physics":
        raise UsageError("--miscale mis-scales a servo of the physics plant: it needs --plant physics")
    if args.hw_command in ("run", "calibrate") and args.plant == "physics" and args.port not in ("virtual", "qemu"):
        raise UsageError(f"--plant physics is the virtual robot's body: it needs --port virtual or qemu, not {args.port!r}")
    return {"run": _run, "calibrate": _calibrate, "compare": _compare, "virtual": _virtual}[args.hw_command](args)
