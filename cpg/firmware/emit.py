"""The generated C constants of an export (`cpg.firmware.export`): the `Emitter` that writes a header and a source
side by side, and the controller's numbers in each format: `float_constants` (float32/float64, the Python arithmetic's
own values), `fixed_constants` (the fixed-point build's Q formats from `cpg.firmware.fixed`'s scales, each constant
converted with a check naming it) and `input_constants` (the sensor inputs of format-2 controllers, `cpg_inputs()`)."""

from __future__ import annotations

import json
import math
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.firmware import fixed as fx
from cpg.firmware.ranges import term_arrays
from cpg.model.inputs import input_plan


class Emitter:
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


def reset_steps(h: float, t_reset: float) -> tuple[int, int]:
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


def float_constants(e: Emitter, controller, T) -> None:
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


def checked_q(value: float, frac: int, what: str) -> int:
    """fx.q, or a one-line UserError naming the quantity that does not fit int32 at Q`frac`."""
    try:
        return fx.q(value, frac)
    except (OverflowError, ValueError):
        raise UserError(f"fixed point cannot hold {what} = {value:.6g}: beyond int32 in its format Q{frac} "
                        f"(+-{fx.INT32_MAX / 2.0**frac:.3g})") from None


def readout_gain(half: float, divisor: float, frac: int, what: str) -> tuple[int, int]:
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


def fixed_constants(e: Emitter, controller, scales: fx.Scales, resets: Sequence[tuple[int, int]]) -> None:
    net = controller.network
    h = net.h
    p, w = net.params(), net.weights()
    F = scales.v_frac
    names = net.names
    n = net.n
    Fg = scales.g_frac

    def qv(i: int, x: float, what: str) -> int:  # v format of neuron i
        return checked_q(x, F[i], f"neuron {names[i]}'s {what}")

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
                (k, checked_q(tg[t], jf[k], f"joint {joints[k].name}'s gain of {names[int(tn[t])]}")))
    spike_first = np.cumsum([0] + [len(x) for x in spike_terms])
    neurons = []
    for i in range(n):
        hb = checked_q(h * p[i, 2], fx.FZ, f"neuron {names[i]}'s h * b")
        neurons.append({
            "ha": qv(i, h * p[i, 1], "h * a"), "hb": hb, "w0": fx.rk4_w(hb), "d": qv(i, p[i, 4], "d"),
            "decay": checked_q(fx.g_decay(h, p[i, 5]), fx.FD, f"neuron {names[i]}'s g decay"),
            "ginc": checked_q(h * p[i, 3], Fg[i], f"neuron {names[i]}'s h * ginc"),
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
        mids.append(checked_q(lo + half, fx.ANGLE_FRAC, f"joint {j.name}'s middle of range_deg"))
        for side, divisor, K, S in (("positive", j.positive, kp, kps), ("negative", j.negative, kn, kns)):
            gain, shift = readout_gain(half, divisor, jf[k], f"joint {j.name}'s scale {side} = {divisor:.6g}")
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
    e.int_array("int32_t", "cpg_init_g", [checked_q(h * st.g[i], Fg[i], f"neuron {names[i]}'s start-up h * g")
                                          for i in range(n)], "h g, G format")
    e.int_array("uint32_t", "cpg_init_fire_steps", [max(0, min(2**32 - 1, int(round(t / h)))) for t in st.t_fire])
    e.int_array("int32_t", "cpg_init_fx", [checked_q(st.x[k], jf[k], f"joint {joints[k].name}'s start-up filter x")
                                           for k in range(len(joints))])
    e.int_array("int32_t", "cpg_init_fy", [checked_q(st.y[k], jf[k], f"joint {joints[k].name}'s start-up filter y")
                                           for k in range(len(joints))])
    e.int_array("uint16_t", "cpg_init_lasttime_steps", [max(0, min(65535, int(round(t / h)))) for t in st.lasttime])
    e.int_array("uint16_t", "cpg_init_tspike_steps", [max(0, min(65535, int(round(t / h)))) for t in st.tspike])


def input_constants(e: Emitter, controller, scales: fx.Scales | None) -> None:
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
        coef.append(checked_q(g, extra, what))
        shift.append(fx.ANGLE_FRAC + extra)
    e.int_array("int32_t", "cpg_in_gain", coef, "h gain, v format per Q16.16 level, << (shift - 16)")
    e.int_array("uint8_t", "cpg_in_gain_shift", shift)
    e.int_array("int32_t", "cpg_in_amplitude",
                [checked_q(h * float(a), F[int(n)], f"input {plan.names[int(k)]}'s pulse into {names[int(n)]}: h * amplitude")
                 for k, n, a in zip(plan.pulse_input, plan.pulse_neuron, plan.amplitude)], "h amplitude, v format")
    e.int_array("int32_t", "cpg_in_threshold",
                [checked_q(float(x), fx.ANGLE_FRAC, f"input {n}'s pulse threshold") for n, x in zip(plan.names, plan.threshold)],
                "Q16.16")
