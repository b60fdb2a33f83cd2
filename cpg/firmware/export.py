"""Controller -> C: the generated constants, a manifest and a Makefile around the portable core.

`export(controller, fmt, out_dir)` writes

    OUT/generated/cpg_params.h, cpg_params.c   the controller's numbers in the chosen format
    OUT/src/...                                a copy of firmware/ (core, HAL, targets)
    OUT/Makefile                               make -C OUT host | host-lib | cortex-m3 | avr
    OUT/manifest.json                          source hash, format, scales, measured ranges

so the directory builds on its own. Float formats repeat the Python arithmetic (float64:
bit for bit); ``fixed`` picks its scales from a simulated run (`cpg.firmware.fixed`).
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.firmware import fixed as fx
from cpg.firmware.ranges import measure_ranges, term_arrays

FORMATS = ("fixed", "float32", "float64")
FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"
MAX_JOINTS = 16


@dataclass(frozen=True)
class ServoCalibration:
    """Angle -> pulse: per-joint tables of (angle_deg, pulse_us) points, else a line through
    centre_us at the middle of the joint's limits with us_per_deg (a placeholder until measured)."""

    centre_us: float = 1500.0
    us_per_deg: float = 10.0
    min_us: int = 500
    max_us: int = 2500
    tables: Mapping[str, Sequence[Sequence[float]]] = field(default_factory=dict)

    def points(self, joint) -> list[tuple[float, int]]:
        if joint.name in self.tables:
            pts = sorted((float(a), int(round(p))) for a, p in self.tables[joint.name])
        else:
            lo, hi = joint.limits_deg
            mid = 0.5 * (lo + hi)
            pts = [(lo, int(round(self.centre_us + self.us_per_deg * (lo - mid)))),
                   (hi, int(round(self.centre_us + self.us_per_deg * (hi - mid))))]
        if len(pts) < 2 or any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise UserError(f"servo calibration of {joint.name}: need >= 2 points with increasing angles")
        for a, p in pts:
            if not self.min_us <= p <= self.max_us:
                raise UserError(f"servo calibration of {joint.name}: pulse {p} us at {a} deg is outside "
                                f"{self.min_us}..{self.max_us} us")
        return pts


@dataclass
class Export:
    out_dir: Path
    fmt: str
    manifest: dict[str, Any]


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


def _fixed_constants(e: _Emitter, controller, scales: fx.Scales, resets: Sequence[tuple[int, int]]) -> None:
    net = controller.network
    h = net.h
    p, w = net.params(), net.weights()
    F = scales.v_frac
    qv = lambda i, x: fx.q(x, F[i])  # noqa: E731 - v format of neuron i
    n = net.n
    Fg = scales.g_frac
    first, src, weight = [0], [], []
    for i in range(n):
        for j in range(n):
            if w[j, i] != 0:
                src.append(j)
                weight.append(qv(i, h * w[j, i]))
        first.append(len(src))
    # each neuron's readout terms (joint, gain in the joint's filter format): a spike adds them to the
    # joints' input sums (integer sums: the same whatever the order)
    tf, tn, tg = term_arrays(controller)
    jf = scales.filter_frac
    spike_terms: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for k in range(len(controller.joints)):
        for t in range(tf[k], tf[k + 1]):
            spike_terms[int(tn[t])].append((k, fx.q(tg[t], jf[k])))
    spike_first = np.cumsum([0] + [len(x) for x in spike_terms])
    if any(len(x) > 255 for x in spike_terms):
        raise UserError(f"controller {controller.name!r}: a neuron feeds more than 255 readout terms")
    neurons = []
    for i in range(n):
        hb = fx.q(h * p[i, 2], fx.FZ)
        neurons.append({
            "ha": qv(i, h * p[i, 1]), "hb": hb, "w0": fx.rk4_w(hb), "d": qv(i, p[i, 4]),
            "decay": fx.q(fx.g_decay(h, p[i, 5]), fx.FD), "ginc": fx.q(h * p[i, 3], Fg[i]),
            "vthresh": qv(i, p[i, 0]), "c": qv(i, p[i, 6]), "gz_half": 1 << (Fg[i] - fx.FZ - 1),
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
    joints = controller.joints
    e.int_array("uint32_t", "cpg_q_k1", [fx.q(2 * math.pi * j.filter.fc1 * h, 24) for j in joints], "2 pi fc1 h, Q24")
    e.int_array("uint32_t", "cpg_q_ah", [fx.q(j.filter.A * h, 24) for j in joints], "A h, Q24")
    e.int_array("uint32_t", "cpg_q_bh", [fx.q(j.filter.B * h, 24) for j in joints], "B h, Q24")
    e.int_array("int32_t", "cpg_q_alpha2",
                [fx.q(h / (1.0 / (2 * math.pi * j.filter.fc2) + h), fx.FA) for j in joints], "Q30")
    mids, kp, kps, kn, kns = [], [], [], [], []
    for k, j in enumerate(joints):
        lo, hi = j.range_deg
        half = (hi - lo) / 2
        mids.append(fx.q(lo + half, fx.ANGLE_FRAC))
        for divisor, K, S in ((j.positive, kp, kps), (j.negative, kn, kns)):
            gain = half / divisor * 2.0 ** (fx.ANGLE_FRAC - jf[k])  # Q16 degrees per filter LSB
            shift = min(62, max(1, 29 - math.floor(math.log2(gain))))
            K.append(fx.q(gain * 2.0**shift, 0))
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
    e.int_array("int32_t", "cpg_init_v", [qv(i, st.v[i]) for i in range(n)])
    e.int_array("int32_t", "cpg_init_g", [fx.q(h * st.g[i], Fg[i]) for i in range(n)], "h g, G format")
    e.int_array("uint32_t", "cpg_init_fire_steps", [int(round(t / h)) for t in st.t_fire])
    e.int_array("int32_t", "cpg_init_fx", [fx.q(st.x[k], jf[k]) for k in range(len(joints))])
    e.int_array("int32_t", "cpg_init_fy", [fx.q(st.y[k], jf[k]) for k in range(len(joints))])
    e.int_array("uint16_t", "cpg_init_lasttime_steps", [min(65535, int(round(t / h))) for t in st.lasttime])
    e.int_array("uint16_t", "cpg_init_tspike_steps", [min(65535, int(round(t / h))) for t in st.tspike])


def generate(controller, fmt: str, *, calibration: ServoCalibration | None = None,
             servo_channels: Mapping[str, int] | None = None, scales: fx.Scales | None = None) -> tuple[str, str]:
    """(cpg_params.h, cpg_params.c) text for `controller` in `fmt`."""
    net = controller.network
    if len(controller.joints) > MAX_JOINTS:
        raise UserError(f"controller {controller.name!r}: the C core handles at most {MAX_JOINTS} joints")
    if net.n > 255:
        raise UserError(f"controller {controller.name!r}: the C core handles at most 255 neurons, got {net.n}")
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
        _float_constants(e, controller, np.float32 if fmt == "float32" else np.float64)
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
           calibration: ServoCalibration | None = None, servo_channels: Mapping[str, int] | None = None) -> Export:
    """Write the generated header, sources, Makefile and manifest for `controller` into `out_dir`."""
    if fmt not in FORMATS:
        raise UserError(f"unknown firmware format {fmt!r}; choose one of {', '.join(FORMATS)}")
    ranges = measure_ranges(controller, range_duration_s)
    scales = fx.choose_scales(controller, ranges, fixed_settings or fx.FixedSettings()) if fmt == "fixed" else None
    header, csrc = generate(controller, fmt, calibration=calibration, servo_channels=servo_channels, scales=scales)
    out = Path(out_dir)
    try:
        (out / "generated").mkdir(parents=True, exist_ok=True)
        if (out / "src").exists():
            shutil.rmtree(out / "src")
        shutil.copytree(FIRMWARE_DIR, out / "src", ignore=shutil.ignore_patterns("*.md", "Makefile.template"))
        shutil.copy(FIRMWARE_DIR / "Makefile.template", out / "Makefile")
        (out / "generated" / "cpg_params.h").write_text(header)
        (out / "generated" / "cpg_params.c").write_text(csrc)
    except OSError as exc:
        raise UserError(f"firmware export: cannot write {out}: {exc.strerror}") from None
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
        "headroom": (fixed_settings or fx.FixedSettings()).headroom if scales else None,
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return Export(out, fmt, manifest)
