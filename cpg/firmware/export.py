"""Controller -> C: the generated constants, a manifest and a Makefile around the portable core.

`export(controller, fmt, out_dir)` writes

    OUT/generated/cpg_params.h, cpg_params.c   the controller's numbers in the chosen format
    OUT/src/...                                a copy of firmware/ (core, HAL, targets)
    OUT/Makefile                               make -C OUT host | host-lib | cortex-m3 | avr
    OUT/manifest.json                          source hash, format, scales, measured ranges, error vs float64

so the directory builds on its own. Float formats repeat the Python arithmetic (float64:
bit for bit); ``fixed`` picks its scales from a simulated run (`cpg.firmware.fixed`).

Before any work, `check_exportable` and `check_range_run` refuse what the core cannot count or
represent; every fixed-point constant is converted with a check naming it; and unless told
otherwise the generated code is built for the host and run against float64 over the range
run, refused past a tolerance (docs/firmware.md, "What an export checks").
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.firmware import fixed as fx
from cpg.firmware.emit import Emitter, fixed_constants, float_constants, input_constants, reset_steps
from cpg.firmware.ranges import combined, measure_ranges, term_arrays, trace_currents
from cpg.robot.servos import PULSE_CENTRE_US, PULSE_MAX_US, PULSE_MIN_US, PULSE_US_PER_DEG, nominal_pulse_us
from cpg.sim.backends import make_instance

FORMATS = ("fixed", "float32", "float64")
FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"
MAX_JOINTS = 16  # uint16_t clamped bits
#: the C core's counters (cpg_core.c): uint8_t neuron indices and per-tick update loop, uint16_t
#: link and readout-term indices, uint8_t readout terms per neuron
MAX_NEURONS = 255
MAX_STEPS_PER_TICK = 255
MAX_LINKS = 65535
MAX_SPIKE_TERMS = 255
#: every format sends commands as Q16.16 degrees (int32): |angle| < 2^15 deg
MAX_ANGLE_DEG = 32767.0
#: the largest sensor level fixed point takes (Q16.16, like the commands)
MAX_LEVEL = MAX_ANGLE_DEG
#: neuron updates of a range run: about a second of the compiled loop on a 2-core VM (3e7 updates
#: in ~1 s), which Ctrl-C cannot interrupt; 60 s of the 16-neuron human controller is 4.8e5
MAX_RANGE_RUN_UPDATES = 3e7
#: worst angle error (deg) of an export against float64 before it is refused (--tolerance)
DEFAULT_TOLERANCE_DEG = 1.0
#: how messages name the range run's length (the command's option, the pipeline's config key)
RANGE_RUN = "range run (--range-run, firmware.range_run_s)"
#: ticks per call when an export is run against float64 (bounded memory, Ctrl-C between calls)
MEASURE_CHUNK_TICKS = 5000


@dataclass(frozen=True)
class ServoCalibration:
    """Angle -> pulse: per-joint tables of (angle_deg, pulse_us) points, else the servos' nominal line
    (`cpg.robot.servos.nominal_pulse_us`: centre_us at the joint's neutral angle, us_per_deg; the serial link's
    mapping too) between the joint's limits (a placeholder until measured)."""

    centre_us: float = float(PULSE_CENTRE_US)
    us_per_deg: float = float(PULSE_US_PER_DEG)
    min_us: int = PULSE_MIN_US  # the servos' pulse limits (cpg.robot.servos): every point must lie inside
    max_us: int = PULSE_MAX_US
    tables: Mapping[str, Sequence[Sequence[float]]] = field(default_factory=dict)

    def points(self, joint) -> list[tuple[float, int]]:
        if joint.name in self.tables:
            pts = sorted((float(a), int(round(p))) for a, p in self.tables[joint.name])
        else:
            pts = [(a, int(round(nominal_pulse_us(a, joint.name, self.centre_us, self.us_per_deg)))) for a in joint.limits_deg]
        if len(pts) < 2 or any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise UserError(f"servo calibration of {joint.name}: need >= 2 points with increasing angles")
        for a, p in pts:
            if not self.min_us <= p <= self.max_us or not 0 <= p <= 65535:
                raise UserError(f"servo calibration of {joint.name}: pulse {p} us at {a} deg is outside "
                                f"{self.min_us}..{self.max_us} us (and 0..65535, the core's uint16_t)")
            if not abs(a) <= MAX_ANGLE_DEG:
                raise UserError(f"servo calibration of {joint.name}: angle {a:g} deg is beyond +-{MAX_ANGLE_DEG:g} deg "
                                "(Q16.16 degrees)")
        # cpg_pulse_us: (angle - a) in Q16 deg (int32) times the slope in Q16 us/deg (int32)
        for (a0, p0), (a1, p1) in zip(pts, pts[1:]):
            if a1 - a0 > MAX_ANGLE_DEG or abs(p1 - p0) / (a1 - a0) > MAX_ANGLE_DEG:
                raise UserError(f"servo calibration of {joint.name}: the segment {a0:g} .. {a1:g} deg "
                                f"({p0} .. {p1} us) does not fit Q16.16: at most {MAX_ANGLE_DEG:g} deg long and "
                                f"{MAX_ANGLE_DEG:g} us/deg steep")
        return pts


@dataclass
class Export:
    out_dir: Path
    fmt: str
    manifest: dict[str, Any]
    measured: "Measured | None" = None


def controller_sha256(controller, source: str | Path | None = None) -> str:
    """sha256 of the controller file's bytes (or of its canonical JSON when there is no file)."""
    if source is not None and Path(source).is_file():
        return hashlib.sha256(Path(source).read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(controller.to_dict(), sort_keys=True).encode()).hexdigest()


def firmware_sources_sha256() -> str:
    digest = hashlib.sha256()
    for path in sorted(FIRMWARE_DIR.rglob("*")):
        if path.is_file() and path.suffix in (".c", ".h", ".S", ".ld", ".template"):
            digest.update(str(path.relative_to(FIRMWARE_DIR)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def check_exportable(controller, fmt: str) -> None:
    """What the C core cannot represent, refused in one line before any work (the range run, a file):
    the counters of cpg_core.c (neurons, updates per tick, links, readout terms) and the Q16.16
    commands of every format."""
    name = controller.name
    net = controller.network
    if fmt not in FORMATS:
        raise UserError(f"unknown firmware format {fmt!r}; choose one of {', '.join(FORMATS)}")
    if len(controller.joints) > MAX_JOINTS:
        raise UserError(f"controller {name!r}: the C core handles at most {MAX_JOINTS} joints, "
                        f"got {len(controller.joints)}")
    if net.n > MAX_NEURONS:
        raise UserError(f"controller {name!r}: the C core handles at most {MAX_NEURONS} neurons, got {net.n}")
    spt = controller.steps_per_tick
    if spt > MAX_STEPS_PER_TICK:
        raise UserError(f"controller {name!r}: servo_tick_s = {controller.servo_tick_s!r} s is {spt} network updates "
                        f"of h = {net.h!r} s per tick; the C core runs at most {MAX_STEPS_PER_TICK} per tick")
    links = int(np.count_nonzero(net.weights()))
    terms = sum(len(j.terms) for j in controller.joints)
    if links > MAX_LINKS or terms > MAX_LINKS:
        raise UserError(f"controller {name!r}: {links} links and {terms} readout terms; the C core indexes at most "
                        f"{MAX_LINKS} of each")
    per_neuron: dict[str, int] = {}
    for j in controller.joints:
        for neuron, _ in j.terms:
            per_neuron[neuron] = per_neuron.get(neuron, 0) + 1
    crowded = [nm for nm, c in per_neuron.items() if c > MAX_SPIKE_TERMS]
    if crowded:
        raise UserError(f"controller {name!r}: neuron {crowded[0]} feeds {per_neuron[crowded[0]]} readout terms; "
                        f"the C core takes at most {MAX_SPIKE_TERMS}")
    if controller.initial_state().step >= 2**32:
        raise UserError(f"controller {name!r}: startup.state step {controller.initial_state().step} does not fit "
                        "the core's 32-bit update counter")
    for j in controller.joints:
        lo, hi = j.limits_deg
        if not max(abs(lo), abs(hi)) <= MAX_ANGLE_DEG:
            raise UserError(f"controller {name!r}: joint {j.name}: limits_deg [{lo:g}, {hi:g}] reach beyond "
                            f"+-{MAX_ANGLE_DEG:g} deg, the range of the core's Q16.16 commands")
    if fmt == "float32":  # a divisor below float32's smallest normal number becomes 0 (y / 0: inf or nan)
        tiny = float(np.finfo(np.float32).tiny)
        for j in controller.joints:
            for side in ("positive", "negative"):
                if getattr(j, side) < tiny:
                    raise UserError(f"controller {name!r}: joint {j.name}: scale {side} = {getattr(j, side):.6g} is below "
                                    f"float32's smallest normal number ({tiny:.3g}): export it as float64 or fixed")
            if not max(abs(v) for v in j.range_deg) < float(np.finfo(np.float32).max) / 2:
                raise UserError(f"controller {name!r}: joint {j.name}: range_deg {list(j.range_deg)} is beyond float32 "
                                "(its half-width would be inf): export it as float64 or fixed")
    if fmt == "fixed" and net.integrator != "split":
        raise UserError(f"controller {name!r}: fixed point implements the split integrator only; "
                        f"this network uses {net.integrator!r} (export it as float32 or float64)")


def check_range_run(controller, fmt: str, range_duration_s: float, measure: bool) -> None:
    """A range run of at least one servo tick and at most `MAX_RANGE_RUN_UPDATES` neuron updates."""
    net = controller.network
    if not (math.isfinite(range_duration_s) and range_duration_s > 0):
        raise UserError(f"{RANGE_RUN} must be a finite number of seconds > 0, got {range_duration_s!r}")
    updates = range_duration_s / net.h * net.n
    if updates > MAX_RANGE_RUN_UPDATES:
        longest = MAX_RANGE_RUN_UPDATES / net.n * net.h
        raise UserError(f"{RANGE_RUN} of {range_duration_s:g} s: {updates:.3g} neuron updates for {net.n} neurons, "
                        f"more than the {MAX_RANGE_RUN_UPDATES:.0e} a range run may take (at most {longest:.4g} s "
                        "for this controller)")
    if (fmt == "fixed" or measure) and range_duration_s < controller.servo_tick_s:
        raise UserError(f"{RANGE_RUN} of {range_duration_s:g} s is shorter than one servo tick "
                        f"({controller.servo_tick_s:g} s)")


def _float64_commands(controller, n_ticks: int) -> np.ndarray:
    """(n_ticks, joints) commands of the numba float64 backend from the start-up state, run in chunks."""
    inst = make_instance(controller, backend="numba")
    return np.concatenate([inst.run(min(MEASURE_CHUNK_TICKS, n_ticks - done)).commands_deg
                           for done in range(0, n_ticks, MEASURE_CHUNK_TICKS)])


def check_range_run_covers_a_period(controller, commands: np.ndarray, range_duration_s: float) -> None:
    """Every joint's float64 command must complete a full period (two upward crossings of its mean)
    within the range run: the fixed-point formats are chosen from what that run reaches, and a run
    of one tick (`--range-run 0.02`) saw a sliver of the cycle and gave firmware 68 deg off."""
    for k, j in enumerate(controller.joints):
        x = commands[:, k] - commands[:, k].mean()
        ups = int(np.count_nonzero((x[:-1] < 0) & (x[1:] >= 0)))
        if ups < 2:
            raise UserError(f"{RANGE_RUN} of {range_duration_s:g} s: joint {j.name}'s "
                            f"command completes no full period in it ({ups} upward crossing(s) of its mean, 2 needed): "
                            "fixed-point formats chosen from part of a cycle can overflow later; give a range run of "
                            "at least one period (a joint that does not oscillate cannot be checked)")


@dataclass(frozen=True)
class Measured:
    """An export's host build against the numba float64 backend over the range run's ticks."""

    ticks: int
    max_angle_error_deg: float
    joint: str
    tick: int
    saturations: int = 0  # fixed: additions/products of v, G or the filter that saturated at int32 (cpg_fixed.h)

    def to_dict(self) -> dict:
        return dict(self.__dict__)

    def describe(self, fmt: str) -> str:
        sat = f"; {self.saturations} saturations of v, G or the filter state" if fmt == "fixed" else ""
        return (f"worst angle error of {fmt} against float64 over {self.ticks} ticks: "
                f"{self.max_angle_error_deg:.3g} deg ({self.joint}, tick {self.tick}){sat}")


def measure_against_float64(controller, fmt: str, header: str, source: str, reference: np.ndarray) -> Measured:
    """Build the generated files as a host library in a temporary directory, run it for the
    reference's ticks and return the largest command difference (deg) from float64."""
    from cpg.firmware.build import make
    from cpg.firmware.ctypes_backend import CInstance

    n_ticks = reference.shape[0]
    with tempfile.TemporaryDirectory(prefix="cpg-firmware-measure-") as tmp:
        _write_tree(Path(tmp), header, source)
        make(tmp, "host-lib")
        inst = CInstance(controller, fmt, library=Path(tmp) / "build" / "host" / "libcpg.so")
        worst, where = -1.0, (0, 0)
        for done in range(0, n_ticks, MEASURE_CHUNK_TICKS):
            cmd = inst.run(min(MEASURE_CHUNK_TICKS, n_ticks - done)).commands_deg
            err = np.abs(cmd - reference[done:done + cmd.shape[0]])
            err = np.where(np.isfinite(err), err, np.inf)
            t, k = np.unravel_index(int(np.argmax(err)), err.shape)
            if err[t, k] > worst:
                worst, where = float(err[t, k]), (done + int(t), int(k))
        saturations = inst.saturations()
    return Measured(n_ticks, worst, controller.joints[where[1]].name, where[0], saturations)


def _write_tree(out: Path, header: str, source: str) -> None:
    """The generated files, a copy of firmware/ and the Makefile: a directory that builds on its own."""
    try:
        (out / "generated").mkdir(parents=True, exist_ok=True)
        if (out / "src").exists():
            shutil.rmtree(out / "src")
        shutil.copytree(FIRMWARE_DIR, out / "src", ignore=shutil.ignore_patterns("*.md", "Makefile.template"))
        shutil.copy(FIRMWARE_DIR / "Makefile.template", out / "Makefile")
        (out / "generated" / "cpg_params.h").write_text(header)
        (out / "generated" / "cpg_params.c").write_text(source)
    except OSError as exc:
        raise UserError(f"firmware export: cannot write {out}: {exc.strerror}") from None


def generate(controller, fmt: str, *, calibration: ServoCalibration | None = None,
             servo_channels: Mapping[str, int] | None = None, scales: fx.Scales | None = None) -> tuple[str, str]:
    """(cpg_params.h, cpg_params.c) text for `controller` in `fmt`."""
    net = controller.network
    check_exportable(controller, fmt)
    e = Emitter(fmt)
    e.define({"fixed": "CPG_FORMAT_FIXED", "float32": "CPG_FORMAT_FLOAT32", "float64": "CPG_FORMAT_FLOAT64"}[fmt], 1)
    e.define("CPG_N_NEURONS", net.n)
    e.define("CPG_N_JOINTS", len(controller.joints))
    e.define("CPG_STEPS_PER_TICK", controller.steps_per_tick)
    e.define("CPG_SERVO_TICK_S", float(controller.servo_tick_s).hex(), "host programs only")
    e.define("CPG_STEP_S", float(net.h).hex(), "h as a double: host programs only")
    e.define("CPG_ORDER_JACOBI", int(net.order == "jacobi"))
    e.define("CPG_INTEGRATOR_JOINT", int(net.integrator == "joint"))
    st = controller.initial_state()
    e.define("CPG_INIT_STEP", f"{int(st.step)}u")
    # IFA2 (1) or plain IFA (0), and for fixed point the updates after a spike at which t_fire > t_reset
    # (float64 sums of h)
    resets = [reset_steps(net.h, t) for t in net.params()[:, 7]]
    e.int_array("uint8_t", "cpg_init_out", [int(bool(x)) for x in st.out])
    if fmt != "fixed":   # fixed point adds each spike's terms (cpg_q_spike_*); float sums them per joint in order
        tf, tn, tg = term_arrays(controller)
        e.int_array("uint16_t", "cpg_term_first", tf, "readout terms of joint j: [first[j], first[j+1])")
        e.int_array("uint8_t", "cpg_term_neuron", tn)
    if fmt == "fixed":
        fixed_constants(e, controller, scales, resets)
    else:
        e.int_array("uint8_t", "cpg_has_reset", [r[0] for r in resets], "IFA2 (1) or plain IFA (0)")
        with np.errstate(over="ignore", invalid="ignore"):  # a constant float32 cannot hold is refused by name
            float_constants(e, controller, np.float32 if fmt == "float32" else np.float64)
    input_constants(e, controller, scales if fmt == "fixed" else None)
    cal = calibration or ServoCalibration()
    pts = [cal.points(j) for j in controller.joints]
    P = max(len(p) for p in pts)
    pts = [p + [(p[-1][0] + k + 1, p[-1][1]) for k in range(P - len(p))] for p in pts]
    e.define("CPG_CAL_POINTS", P)
    e.matrix("int32_t", "cpg_cal_angle_q16", [[fx.q(a, fx.ANGLE_FRAC) for a, _ in p] for p in pts])
    e.matrix("uint16_t", "cpg_cal_pulse_us", [[int(u) for _, u in p] for p in pts], lambda v: f"{v}u")
    slopes = [[fx.q((b[1] - a[1]) / (b[0] - a[0]), 16) for a, b in zip(p, p[1:])] + [0] for p in pts]
    e.matrix("int32_t", "cpg_cal_slope_q16", slopes)
    channels = servo_channels or {}
    e.int_array("uint8_t", "cpg_servo_channel", [channels.get(j.name, k) for k, j in enumerate(controller.joints)],
                "HAL servo/sensor channel of each joint")
    neuron_names = ", ".join(json.dumps(name) for name in net.names)
    e.h.append(f"extern const char *const cpg_neuron_names[{net.n}];")
    e.c.append(f"const char *const cpg_neuron_names[{net.n}] = {{{neuron_names}}};")
    names = ", ".join(json.dumps(j.name) for j in controller.joints)
    e.h.append(f"extern const char *const cpg_joint_names[{len(controller.joints)}];")
    e.c.append(f"const char *const cpg_joint_names[{len(controller.joints)}] = {{{names}}};")
    guard = "CPG_PARAMS_H"
    includes = ["#include <stdint.h>"] + (['#include "cpg_fixed.h"  /* cpg_neuron_q_t */'] if fmt == "fixed" else [])
    header = "\n".join([f"/* Generated by `cpg firmware export` ({fmt}) for controller {controller.name!r}: do not edit. */",
                        f"#ifndef {guard}", f"#define {guard}", *includes, "", *e.h, "",
                        f"#endif /* {guard} */", ""])
    source = "\n".join([f"/* Generated by `cpg firmware export` ({fmt}): do not edit. */", '#include "cpg_params.h"',
                        "", *e.c, ""])
    return header, source


def _with_inputs(controller, ranges, trace):
    """(ranges, manifest record, per-neuron largest |external current|) of a controller with sensor inputs:
    the open-loop range run combined with a range run fed `trace` (samples as ``inst.tick`` takes them,
    e.g. a physics closed-loop run's sensor levels). Open loop: (ranges, None, None)."""
    if controller.inputs is None or not controller.inputs.sensors:
        return ranges, None, None
    if trace is None:
        return ranges, {"method": "open-loop range run only (no sensor trace given): inputs beyond it saturate, counted"}, None
    if len(trace) < 1:
        raise UserError("firmware export: the sensor trace for the range run has no samples")
    currents = trace_currents(controller, trace)
    fed = measure_ranges(controller, len(trace) * controller.servo_tick_s, currents)
    digest = hashlib.sha256(np.ascontiguousarray(currents).tobytes()).hexdigest()
    record = {"method": "open-loop range run and a range run fed a sensor trace", "trace_ticks": len(trace),
              "trace_currents_sha256": digest, "current_min": currents.min(axis=0).tolist(),
              "current_max": currents.max(axis=0).tolist(), "trace_ranges": fed.to_dict()}
    return combined(ranges, fed), record, np.abs(currents).max(axis=0)


def export(controller, fmt: str, out_dir: str | Path, *, source: str | Path | None = None,
           range_duration_s: float = 60.0, fixed_settings: fx.FixedSettings | None = None,
           calibration: ServoCalibration | None = None, servo_channels: Mapping[str, int] | None = None,
           tolerance_deg: float | None = DEFAULT_TOLERANCE_DEG, measure: bool = True,
           sensor_trace: Sequence[Mapping[str, Any] | None] | None = None) -> Export:
    """Write the generated header, sources, Makefile and manifest for `controller` into `out_dir`.

    Checks first (`check_exportable`), then the range run; a fixed-point export needs a range run
    that covers a period of every joint. With `measure`, the generated code is built for the host
    and run against float64 over the range run's ticks (manifest ``float64_agreement``); a worst
    angle error above `tolerance_deg` is refused (None: recorded, not refused). Nothing is written
    to `out_dir` before every check passed. A controller with sensor inputs has its ranges measured
    fed `sensor_trace` too (`_with_inputs`; the manifest's ``range_inputs`` says on what)."""
    settings = fixed_settings or fx.FixedSettings()
    check_exportable(controller, fmt)
    check_range_run(controller, fmt, range_duration_s, measure)
    ranges = measure_ranges(controller, range_duration_s)
    ranges, range_inputs, i_ext_max = _with_inputs(controller, ranges, sensor_trace)
    n_ticks = int(range_duration_s / controller.servo_tick_s + 1e-9)
    reference = _float64_commands(controller, n_ticks) if (measure or fmt == "fixed") else None
    if fmt == "fixed":
        check_range_run_covers_a_period(controller, reference, range_duration_s)
    extra = () if i_ext_max is None else (i_ext_max,)  # an open-loop controller's call is the one it always was
    scales = fx.choose_scales(controller, ranges, settings, *extra) if fmt == "fixed" else None
    header, csrc = generate(controller, fmt, calibration=calibration, servo_channels=servo_channels, scales=scales)
    measured = measure_against_float64(controller, fmt, header, csrc, reference) if measure else None
    if measured is not None and tolerance_deg is not None and not measured.max_angle_error_deg <= tolerance_deg:
        raise UserError(f"{fmt} firmware of {controller.name!r} is {measured.max_angle_error_deg:.3g} deg off float64 "
                        f"({measured.joint} at tick {measured.tick}, over the {range_duration_s:g} s range run), "
                        f"beyond the tolerance of {tolerance_deg:g} deg (cpg firmware export --tolerance; --accept-error exports it anyway)")
    out = Path(out_dir)
    _write_tree(out, header, csrc)
    manifest = {
        "controller": controller.name,
        "controller_sha256": controller_sha256(controller, source),
        "source": str(source) if source is not None else None,
        "format": fmt,
        "firmware_sources_sha256": firmware_sources_sha256(),
        "neurons": controller.network.n,
        "joints": controller.joint_names,
        "steps_per_tick": controller.steps_per_tick,
        "startup": controller.startup,
        "range_run_s": range_duration_s,
        "measured_ranges": ranges.to_dict(),
        **({"range_inputs": range_inputs} if range_inputs is not None else {}),
        "scales": scales.to_dict() if scales else None,
        "headroom": settings.headroom if scales else None,
    }
    if measured is not None:
        manifest["float64_agreement"] = {**measured.to_dict(), "tolerance_deg": tolerance_deg}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return Export(out, fmt, manifest, measured)
