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
from cpg.firmware.ranges import measure_ranges, term_arrays
from cpg.model.inputs import input_plan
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


class _Emitter:
    """Writes C declarations (header) and definitions (source) side by side."""

    def __init__(self, fmt: str):
        self.fmt = fmt
        self.h: list[str] = []
        self.c: list[str] = []
        self.real = {"fixed": "int32_t", "float32": "float", "float64": "double"}[fmt]

    def lit(self, value: float) -> str:
        if self.fmt == "float32":
            return float(np.float32(value)).hex() + "f"
        return float(value).hex()

    def define(self, name: str, value: Any, comment: str = "") -> None:
        self.h.append(f"#define {name} {value}" + (f"  /* {comment} */" if comment else ""))

    def array(self, ctype: str, name: str, values: Sequence, fmt=str, comment: str = "") -> None:
        values = list(values)
        body = ", ".join(fmt(v) for v in values) if values else "0"
        size = max(1, len(values))
        if comment:
            self.h.append(f"/* {comment} */")
        self.h.append(f"extern const {ctype} {name}[{size}];")
        self.c.append(f"const {ctype} {name}[{size}] = {{{body}}};")

    def real_array(self, name: str, values: Sequence[float], comment: str = "") -> None:
        for k, v in enumerate(values):  # e.g. a range_deg of 1e39 is inf in float32
            if not np.isfinite(v):
                raise UserError(f"{self.fmt} cannot hold {name}[{k}] ({comment or 'a controller constant'}): {v}")
        self.array(self.real, name, values, self.lit, comment)

    def int_array(self, ctype: str, name: str, values: Sequence[int], comment: str = "") -> None:
        self.array(ctype, name, [int(v) for v in values], lambda v: str(v) + ("u" if ctype.startswith("u") else ""),
                   comment)

    def struct_array(self, ctype: str, name: str, rows: Sequence[Mapping[str, int]], comment: str = "") -> None:
        """An array of structs (designated initializers), e.g. the fixed build's cpg_neuron_q."""
        if comment:
            self.h.append(f"/* {comment} */")
        self.h.append(f"extern const {ctype} {name}[{len(rows)}];")
        body = ",\n    ".join("{" + ", ".join(f".{k} = {v}" for k, v in r.items()) + "}" for r in rows)
        self.c.append(f"const {ctype} {name}[{len(rows)}] = {{\n    {body}\n}};")

    def matrix(self, ctype: str, name: str, rows: Sequence[Sequence], fmt=str) -> None:
        cols = len(rows[0])
        self.h.append(f"extern const {ctype} {name}[{len(rows)}][{cols}];")
        body = ", ".join("{" + ", ".join(fmt(v) for v in r) + "}" for r in rows)
        self.c.append(f"const {ctype} {name}[{len(rows)}][{cols}] = {{{body}}};")


def _reset_steps(h: float, t_reset: float) -> tuple[int, int]:
    """(has_reset, K): the fewest updates n with (h + h + ... n times, in float64) > t_reset."""
    if not math.isfinite(t_reset):
        return 0, 0
    if t_reset < 0:
        return 1, 0
    n, tf = 0, 0.0
    while tf <= t_reset:
        tf += h
        n += 1
        if n >= 2**32 - 2:
            return 0, 0  # longer than any run the 32-bit counter covers: never resets
    return 1, n


def _float_constants(e: _Emitter, controller, T) -> None:
    net = controller.network
    h = T(net.h)
    e.define("CPG_H", e.lit(h))
    e.define("CPG_HALF_H", e.lit(T(0.5) * h), "0.5 * h")
    e.define("CPG_SIXTH_H", e.lit(h / T(6.0)), "h / 6")
    p = net.params()
    for k, name in enumerate(("vthresh", "a", "b", "ginc", "d", "tau", "c")):
        e.real_array(f"cpg_{name}", [T(x) for x in p[:, k]])
    e.real_array("cpg_t_reset", [T(x) if math.isfinite(x) else T(0) for x in p[:, 7]], "unused where cpg_has_reset is 0")
    two_pi = T(2.0) * T(math.pi)
    e.real_array("cpg_two_pi_fc1", [two_pi * T(j.filter.fc1) for j in controller.joints], "2 pi fc1")
    e.real_array("cpg_alpha2", [h / (T(1.0) / (two_pi * T(j.filter.fc2)) + h) for j in controller.joints],
                 "h / (1/(2 pi fc2) + h)")
    e.real_array("cpg_filter_a", [T(j.filter.A) for j in controller.joints])
    e.real_array("cpg_filter_b", [T(j.filter.B) for j in controller.joints])
    lo = [T(j.range_deg[0]) for j in controller.joints]
    half = [(T(j.range_deg[1]) - T(j.range_deg[0])) / T(2.0) for j in controller.joints]
    for j, hv in zip(controller.joints, half):
        if not hv > 0:  # the readout's slope would be 0 (0 * inf: nan)
            raise UserError(f"{e.fmt} cannot tell joint {j.name}'s range_deg {list(j.range_deg)} ends apart")
    e.real_array("cpg_mid", [a + b for a, b in zip(lo, half)], "lo + half of range_deg")
    e.real_array("cpg_half", half, "(hi - lo) / 2 of range_deg")
    e.real_array("cpg_scale_pos", [T(j.positive) for j in controller.joints])
    e.real_array("cpg_scale_neg", [T(j.negative) for j in controller.joints])
    e.real_array("cpg_limit_lo", [T(j.limits_deg[0]) for j in controller.joints])
    e.real_array("cpg_limit_hi", [T(j.limits_deg[1]) for j in controller.joints])
    w = net.weights()
    first, src, weight = [0], [], []
    for i in range(net.n):
        for j in range(net.n):
            if w[j, i] != 0:
                src.append(j)
                weight.append(T(w[j, i]))
        first.append(len(src))
    e.int_array("uint16_t", "cpg_link_first", first, "links into neuron i: [first[i], first[i+1])")
    e.int_array("uint8_t", "cpg_link_source", src, "ascending source order (the summation order)")
    e.real_array("cpg_link_weight", weight)
    tf, tn, tg = term_arrays(controller)
    e.real_array("cpg_term_gain", [T(g) for g in tg])
    st = controller.initial_state()
    e.real_array("cpg_init_v", [T(x) for x in st.v])
    e.real_array("cpg_init_g", [T(x) for x in st.g])
    e.real_array("cpg_init_t_fire", [T(x) for x in st.t_fire])
    e.real_array("cpg_init_fx", [T(x) for x in st.x])
    e.real_array("cpg_init_fy", [T(x) for x in st.y])
    e.real_array("cpg_init_lasttime", [T(x) for x in st.lasttime])
    e.real_array("cpg_init_tspike", [T(x) for x in st.tspike])


def _checked_q(value: float, frac: int, what: str) -> int:
    """fx.q, or a one-line UserError naming the quantity that does not fit int32 at Q`frac`."""
    try:
        return fx.q(value, frac)
    except (OverflowError, ValueError):
        raise UserError(f"fixed point cannot hold {what} = {value:.6g}: beyond int32 in its format Q{frac} "
                        f"(+-{fx.INT32_MAX / 2.0**frac:.3g})") from None


def _readout_gain(half: float, divisor: float, frac: int, what: str) -> tuple[int, int]:
    """(K, shift) with K / 2^shift = Q16 degrees per LSB of y (the joint's filter format), K in int32.

    The core computes mid + (y K + 2^(shift-1)) >> shift in 64 bits and clamps that to the limits
    (saturating the angle before the limits to int32), so any y is safe; only K must be representable."""
    gain = half / divisor * 2.0 ** (fx.ANGLE_FRAC - frac)
    if not (math.isfinite(gain) and gain * 2.0 <= fx.INT32_MAX):
        raise UserError(f"fixed point cannot hold {what}: one step of the filter output (2^-{frac}) moves the "
                        f"angle by {gain / 2.0**fx.ANGLE_FRAC:.3g} deg (half range {half:.6g} deg / divisor "
                        f"{divisor:.6g}); at most {fx.INT32_MAX / 2.0 ** (fx.ANGLE_FRAC + 1):.6g} deg fit")
    if gain == 0.0:
        return 0, 1
    shift = min(62, max(1, 29 - math.floor(math.log2(gain))))
    return fx.q(gain * 2.0**shift, 0), shift


def _fixed_constants(e: _Emitter, controller, scales: fx.Scales, resets: Sequence[tuple[int, int]]) -> None:
    net = controller.network
    h = net.h
    p, w = net.params(), net.weights()
    F = scales.v_frac
    names = net.names
    n = net.n
    Fg = scales.g_frac

    def qv(i: int, x: float, what: str) -> int:  # v format of neuron i
        return _checked_q(x, F[i], f"neuron {names[i]}'s {what}")

    first, src, weight = [0], [], []
    for i in range(n):
        for j in range(n):
            if w[j, i] != 0:
                src.append(j)
                weight.append(qv(i, h * w[j, i], f"h * weight from {names[j]}"))
        first.append(len(src))
    # each neuron's readout terms (joint, gain in the joint's filter format): a spike adds them to the
    # joints' input sums (integer sums: the same whatever the order)
    tf, tn, tg = term_arrays(controller)
    jf = scales.filter_frac
    joints = controller.joints
    spike_terms: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for k in range(len(joints)):
        for t in range(tf[k], tf[k + 1]):
            spike_terms[int(tn[t])].append(
                (k, _checked_q(tg[t], jf[k], f"joint {joints[k].name}'s gain of {names[int(tn[t])]}")))
    spike_first = np.cumsum([0] + [len(x) for x in spike_terms])
    neurons = []
    for i in range(n):
        hb = _checked_q(h * p[i, 2], fx.FZ, f"neuron {names[i]}'s h * b")
        neurons.append({
            "ha": qv(i, h * p[i, 1], "h * a"), "hb": hb, "w0": fx.rk4_w(hb), "d": qv(i, p[i, 4], "d"),
            "decay": _checked_q(fx.g_decay(h, p[i, 5]), fx.FD, f"neuron {names[i]}'s g decay"),
            "ginc": _checked_q(h * p[i, 3], Fg[i], f"neuron {names[i]}'s h * ginc"),
            "vthresh": qv(i, p[i, 0], "vthresh"), "c": qv(i, p[i, 6], "c"), "gz_half": 1 << (Fg[i] - fx.FZ - 1),
            "reset_steps": f"{resets[i][1]}u", "link_end": f"{first[i + 1]}u",
            "spike_first": f"{spike_first[i]}u", "spike_n": f"{len(spike_terms[i])}u", "gz_shift": f"{Fg[i] - fx.FZ}u",
            "has_reset": f"{resets[i][0]}u"})
    e.struct_array("cpg_neuron_q_t", "cpg_neuron_q", neurons,
                   "per neuron (cpg_fixed.h): h a, h b (Q24), P(h b) - 1 as the core computes it (Q24), d, "
                   "1 - g's decay factor (Q32), h ginc (G format), vthresh, c; the rest in the neuron's v format")
    e.int_array("int32_t", "cpg_q_w_table", fx.W_TABLE,
                "W(z) = P(z) - 1 at z = i / 512, Q24 (the same for every controller): the core interpolates")
    e.int_array("uint8_t", "cpg_q_g_frac", Fg, "fraction bits of G = h g per neuron (host programs only)")
    e.int_array("uint8_t", "cpg_link_source", src, "links into neuron i: [link_end of i - 1, link_end of i)")
    e.int_array("int32_t", "cpg_link_weight", weight, "h * weight in the target's v format")
    e.int_array("uint8_t", "cpg_q_spike_joint", [k for x in spike_terms for k, _ in x],
                "the readout terms neuron after neuron: [spike_first, spike_first + spike_n) of cpg_neuron_q[i]")
    e.int_array("int32_t", "cpg_q_spike_gain", [g for x in spike_terms for _, g in x],
                "their gains in the joint's filter format")
    e.int_array("uint32_t", "cpg_q_k1", [fx.q(2 * math.pi * j.filter.fc1 * h, 24) for j in joints], "2 pi fc1 h, Q24")
    e.int_array("uint32_t", "cpg_q_ah", [fx.q(j.filter.A * h, 24) for j in joints], "A h, Q24")
    e.int_array("uint32_t", "cpg_q_bh", [fx.q(j.filter.B * h, 24) for j in joints], "B h, Q24")
    e.int_array("int32_t", "cpg_q_alpha2",
                [fx.q(h / (1.0 / (2 * math.pi * j.filter.fc2) + h), fx.FA) for j in joints], "Q30")
    mids, kp, kps, kn, kns = [], [], [], [], []
    for k, j in enumerate(joints):
        lo, hi = j.range_deg
        half = (hi - lo) / 2
        mids.append(_checked_q(lo + half, fx.ANGLE_FRAC, f"joint {j.name}'s middle of range_deg"))
        for side, divisor, K, S in (("positive", j.positive, kp, kps), ("negative", j.negative, kn, kns)):
            gain, shift = _readout_gain(half, divisor, jf[k], f"joint {j.name}'s scale {side} = {divisor:.6g}")
            K.append(gain)
            S.append(shift)
    e.int_array("int32_t", "cpg_q_mid", mids, "lo + half of range_deg, Q16 deg")
    e.int_array("int32_t", "cpg_q_kpos", kp, "half / positive, Q16 deg per filter LSB << shift")
    e.int_array("uint8_t", "cpg_q_kpos_shift", kps)
    e.int_array("int32_t", "cpg_q_kneg", kn)
    e.int_array("uint8_t", "cpg_q_kneg_shift", kns)
    e.int_array("int32_t", "cpg_limit_lo", [fx.q(j.limits_deg[0], fx.ANGLE_FRAC) for j in joints], "Q16 deg")
    e.int_array("int32_t", "cpg_limit_hi", [fx.q(j.limits_deg[1], fx.ANGLE_FRAC) for j in joints], "Q16 deg")
    st = controller.initial_state()
    e.int_array("uint8_t", "cpg_q_v_frac", F, "fraction bits of each neuron's v format (host programs only)")
    e.int_array("uint8_t", "cpg_q_filter_frac", jf, "fraction bits of each joint's filter format (host programs only)")
    e.int_array("int32_t", "cpg_init_v", [qv(i, st.v[i], "start-up v") for i in range(n)])
    e.int_array("int32_t", "cpg_init_g", [_checked_q(h * st.g[i], Fg[i], f"neuron {names[i]}'s start-up h * g")
                                          for i in range(n)], "h g, G format")
    e.int_array("uint32_t", "cpg_init_fire_steps", [max(0, min(2**32 - 1, int(round(t / h)))) for t in st.t_fire])
    e.int_array("int32_t", "cpg_init_fx", [_checked_q(st.x[k], jf[k], f"joint {joints[k].name}'s start-up filter x")
                                           for k in range(len(joints))])
    e.int_array("int32_t", "cpg_init_fy", [_checked_q(st.y[k], jf[k], f"joint {joints[k].name}'s start-up filter y")
                                           for k in range(len(joints))])
    e.int_array("uint16_t", "cpg_init_lasttime_steps", [max(0, min(65535, int(round(t / h)))) for t in st.lasttime])
    e.int_array("uint16_t", "cpg_init_tspike_steps", [max(0, min(65535, int(round(t / h)))) for t in st.tspike])


#: the largest sensor level fixed point takes (Q16.16, like the commands)
MAX_LEVEL = MAX_ANGLE_DEG


def _input_constants(e: _Emitter, controller, scales: fx.Scales | None) -> None:
    """The sensor inputs (format version 2) for cpg_inputs(): `cpg.model.inputs.input_plan` as C arrays.
    Fixed point: a gain term is h gain in the neuron's v format per Q16.16 level unit, kept as an
    int32 with its own shift (so small gains keep their digits); a pulse is h amplitude in the v
    format; a threshold is Q16.16."""
    inputs = controller.inputs
    if inputs is None:
        return
    net = controller.network
    names = net.names
    plan = input_plan(inputs, names)
    e.define("CPG_N_INPUTS", len(plan.names))
    e.define("CPG_N_GAIN_TERMS", plan.gain.shape[0])
    e.define("CPG_N_PULSE_TERMS", plan.amplitude.shape[0])
    e.int_array("uint8_t", "cpg_in_gain_input", plan.gain_input, "gain terms, file order: input, neuron, gain")
    e.int_array("uint8_t", "cpg_in_gain_neuron", plan.gain_neuron)
    e.int_array("uint8_t", "cpg_in_pulse_input", plan.pulse_input, "pulse terms, file order: input, neuron, amplitude")
    e.int_array("uint8_t", "cpg_in_pulse_neuron", plan.pulse_neuron)
    e.int_array("uint8_t", "cpg_in_has_pulse", plan.has_pulse.astype(int), "per input")
    e.int_array("uint8_t", "cpg_in_rising", plan.edge_rising.astype(int), "1 rising, 0 falling edge")
    e.int_array("uint16_t", "cpg_in_ticks", plan.ticks, "pulse length in ticks")
    input_names_c = ", ".join(json.dumps(n) for n in plan.names)
    e.h.append(f"extern const char *const cpg_input_names[{len(plan.names)}];")
    e.c.append(f"const char *const cpg_input_names[{len(plan.names)}] = {{{input_names_c}}};")
    if scales is None:
        T = np.float32 if e.fmt == "float32" else np.float64
        e.real_array("cpg_in_gain", [T(g) for g in plan.gain])
        e.real_array("cpg_in_amplitude", [T(a) for a in plan.amplitude])
        e.real_array("cpg_in_threshold", [T(t) for t in plan.threshold])
        return
    h, F = net.h, scales.v_frac
    coef, shift = [], []
    for t in range(plan.gain.shape[0]):
        i, g = int(plan.gain_neuron[t]), float(plan.gain[t]) * h * 2.0 ** F[int(plan.gain_neuron[t])]
        what = f"input {plan.names[int(plan.gain_input[t])]}'s gain into {names[i]} ({plan.gain[t]:.6g})"
        extra = 46 if g == 0 else min(46, math.floor(math.log2(2.0**30 / abs(g))))
        if extra < -15:
            raise UserError(f"fixed point cannot hold {what}: h * gain is beyond int32 in the neuron's v format")
        coef.append(_checked_q(g, extra, what))
        shift.append(fx.ANGLE_FRAC + extra)
    e.int_array("int32_t", "cpg_in_gain", coef, "h gain, v format per Q16.16 level, << (shift - 16)")
    e.int_array("uint8_t", "cpg_in_gain_shift", shift)
    e.int_array("int32_t", "cpg_in_amplitude",
                [_checked_q(h * float(a), F[int(n)], f"input {plan.names[int(k)]}'s pulse into {names[int(n)]}: h * amplitude")
                 for k, n, a in zip(plan.pulse_input, plan.pulse_neuron, plan.amplitude)], "h amplitude, v format")
    e.int_array("int32_t", "cpg_in_threshold",
                [_checked_q(float(x), fx.ANGLE_FRAC, f"input {n}'s pulse threshold") for n, x in zip(plan.names, plan.threshold)],
                "Q16.16")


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
    e = _Emitter(fmt)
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
    resets = [_reset_steps(net.h, t) for t in net.params()[:, 7]]
    e.int_array("uint8_t", "cpg_init_out", [int(bool(x)) for x in st.out])
    if fmt != "fixed":   # fixed point adds each spike's terms (cpg_q_spike_*); float sums them per joint in order
        tf, tn, tg = term_arrays(controller)
        e.int_array("uint16_t", "cpg_term_first", tf, "readout terms of joint j: [first[j], first[j+1])")
        e.int_array("uint8_t", "cpg_term_neuron", tn)
    if fmt == "fixed":
        _fixed_constants(e, controller, scales, resets)
    else:
        e.int_array("uint8_t", "cpg_has_reset", [r[0] for r in resets], "IFA2 (1) or plain IFA (0)")
        with np.errstate(over="ignore", invalid="ignore"):  # a constant float32 cannot hold is refused by name
            _float_constants(e, controller, np.float32 if fmt == "float32" else np.float64)
    _input_constants(e, controller, scales if fmt == "fixed" else None)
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


def export(controller, fmt: str, out_dir: str | Path, *, source: str | Path | None = None,
           range_duration_s: float = 60.0, fixed_settings: fx.FixedSettings | None = None,
           calibration: ServoCalibration | None = None, servo_channels: Mapping[str, int] | None = None,
           tolerance_deg: float | None = DEFAULT_TOLERANCE_DEG, measure: bool = True) -> Export:
    """Write the generated header, sources, Makefile and manifest for `controller` into `out_dir`.

    Checks first (`check_exportable`), then the range run; a fixed-point export needs a range run
    that covers a period of every joint. With `measure`, the generated code is built for the host
    and run against float64 over the range run's ticks (manifest ``float64_agreement``); a worst
    angle error above `tolerance_deg` is refused (None: recorded, not refused). Nothing is written
    to `out_dir` before every check passed."""
    settings = fixed_settings or fx.FixedSettings()
    check_exportable(controller, fmt)
    check_range_run(controller, fmt, range_duration_s, measure)
    ranges = measure_ranges(controller, range_duration_s)
    n_ticks = int(range_duration_s / controller.servo_tick_s + 1e-9)
    reference = _float64_commands(controller, n_ticks) if (measure or fmt == "fixed") else None
    if fmt == "fixed":
        check_range_run_covers_a_period(controller, reference, range_duration_s)
    scales = fx.choose_scales(controller, ranges, settings) if fmt == "fixed" else None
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
        "scales": scales.to_dict() if scales else None,
        "headroom": settings.headroom if scales else None,
    }
    if measured is not None:
        manifest["float64_agreement"] = {**measured.to_dict(), "tolerance_deg": tolerance_deg}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return Export(out, fmt, manifest, measured)
