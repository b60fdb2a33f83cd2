"""Fixed-point scales for the C core, chosen per quantity from simulated ranges.

The evolved parameters span 1e-3 .. 1e9, so no single Q format fits. Each neuron gets
its own format for v (and for everything added to v: h a, the coupling weights times h,
G d, z v): the most fraction bits that keep the largest magnitude the run reached, times
the headroom, inside int32. Dimensionless quantities have fixed formats: z = h (b + g),
G = h g and P(z) in Q28 (|z| < 8; RK4 itself is unstable beyond z = 2.79), the decay
factor of g and the filter coefficients in Q30 (G = h g itself is stored per neuron in Q28 ..
Q60, its increments h*ginc can be ~1e-5), the filter's input gain in Q24. Each
joint's filter (spike sum, x, y) gets its own format the same way. Everything is a
constant of the generated header; the shifts in the C code are compile-time constants.

A controller that cannot fit is refused with a `UserError` naming the parameter and the
range that does not fit (never a silent overflow).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cpg.errors import UserError
from cpg.firmware.ranges import Ranges

INT32_MAX = 2**31 - 1
FZ = 28  # z, G, P(z)
FA = 30  # g decay factor, filter alpha
FG1 = 24  # filter gain1 = alpha1 (1 + B lasttime)
ANGLE_FRAC = 16  # commands: Q16.16 degrees
MAX_FRAC = 28  # more fraction bits than this buys nothing for v or the filter
MAX_G_FRAC = 60


@dataclass(frozen=True)
class FixedSettings:
    """headroom: factor between the largest simulated magnitude and the int32 limit;
    min_v_resolution: the smallest v step (2^-frac) allowed, as a fraction of vthresh - c;
    min_filter_bits: fewest fraction bits of a joint's filter format."""

    headroom: float = 4.0
    min_v_resolution: float = 1e-3
    min_filter_bits: int = 12


def _frac_bits(magnitude: float, headroom: float) -> int:
    """Most fraction bits f with magnitude * headroom * 2^f <= INT32_MAX."""
    if magnitude <= 0:
        return MAX_FRAC
    return min(MAX_FRAC, math.floor(math.log2(INT32_MAX / (magnitude * headroom))))


def q(value: float, frac: int) -> int:
    """round(value * 2^frac), checked to fit int32."""
    r = int(round(value * 2.0**frac))
    if not -(2**31) <= r <= INT32_MAX:
        raise OverflowError(f"{value} does not fit Q{frac}")
    return r


def mulq(a: int, b: int, s: int) -> int:
    """The core's CPG_MULQ: round(a*b / 2^s) with an arithmetic shift, kept to int32."""
    r = (a * b + (1 << (s - 1))) >> s
    return ((r + 2**31) % 2**32) - 2**31


def rk4_factor_q28(z: int) -> int:
    """P(z) = 1 - z/2 + z^2/6 - z^3/24 for z in Q28, with the core's exact integer operations."""
    p = 44739243 - mulq(z, 11184811, FZ)
    p = mulq(z, p, FZ) - (1 << (FZ - 1))
    return (1 << FZ) + mulq(z, p, FZ)


@dataclass(frozen=True)
class Scales:
    v_frac: list[int]  # per neuron
    g_frac: list[int]  # per neuron: G = h g
    filter_frac: list[int]  # per joint
    neuron_bound: list[dict]  # per neuron: the magnitudes that set v_frac
    joint_bound: list[dict]

    def to_dict(self) -> dict:
        return {"z_frac": FZ, "decay_frac": FA, "filter_gain_frac": FG1, "angle_frac": ANGLE_FRAC,
                "v_frac": self.v_frac, "g_frac": self.g_frac, "filter_frac": self.filter_frac,
                "neurons": self.neuron_bound, "joints": self.joint_bound}


def choose_scales(controller, ranges: Ranges, settings: FixedSettings) -> Scales:
    """Per-neuron and per-joint formats, or a one-line UserError for what cannot fit."""
    net = controller.network
    if net.integrator != "split":
        raise UserError(f"controller {controller.name!r}: fixed point implements the split integrator only; "
                        f"this network uses {net.integrator!r} (export it as float32 or float64)")
    h = net.h
    params, w = net.params(), net.weights()
    # z = h (b + g) is bounded by RK4's stability (2.79): Q28 (< 8) keeps a fixed 2x margin over z_limit
    z_limit = 2.0 ** (31 - FZ) / 2.0
    v_frac, g_frac, bounds = [], [], []
    for i, name in enumerate(net.names):
        vth, a, b, ginc, d, tau, c, t_reset = params[i]
        if ranges.z[i] > z_limit:
            raise UserError(f"fixed point: neuron {name}: h*(b + g) reaches {ranges.z[i]:.3g} (b = {b:.6g}), "
                            f"beyond the {z_limit:.3g} that Q{FZ} holds with a 2x margin")
        if abs(1.0 - h / tau) > 2.0 ** (31 - FA) / 1.01:
            raise UserError(f"fixed point: neuron {name}: tau = {tau:.6g} s makes g's decay factor leave Q{FA}")
        worst_input = abs(h * a) + float(np.abs(h * w[:, i]).sum())
        candidates = {
            "v": float(ranges.v[i]), "h*(a+I)": float(ranges.h_input[i]), "h*g*d": float(ranges.gd[i]),
            "z*v": float(ranges.zv[i]), "e": float(ranges.e[i]), "vthresh": abs(vth), "c": abs(c), "d": abs(d),
            "h*a + sum|h*w|": worst_input,
        }
        culprit = max(candidates, key=candidates.get)
        bits = _frac_bits(candidates[culprit], settings.headroom)
        needed = math.ceil(math.log2(1.0 / (settings.min_v_resolution * max(abs(vth - c), 1e-300))))
        if bits < needed:
            raise UserError(
                f"fixed point cannot hold neuron {name}: {_describe(culprit, i, net, w)} reaches "
                f"{candidates[culprit]:.3g} ({_driver(i, net, w, float(ranges.G[i]))}), which leaves {bits} "
                f"fraction bits of int32 (headroom "
                f"{settings.headroom:g}); resolving vthresh - c = {vth - c:.3g} to {settings.min_v_resolution:g} "
                f"needs {needed}")
        v_frac.append(bits)
        # G = h g gets its own format (Q28 .. Q60): its increments h*ginc can be ~1e-5
        g_max = max(float(ranges.G[i]), abs(h * ginc))
        gbits = max(FZ + 1, min(MAX_G_FRAC, math.floor(math.log2(INT32_MAX / (max(g_max, 1e-300) * settings.headroom)))))
        g_frac.append(gbits)
        bounds.append({"neuron": name, "frac": bits, "g_frac": gbits, "limited_by": culprit,
                       "magnitude": candidates[culprit], "v_max": float(ranges.v[i]), "G_max": g_max,
                       "z_max": float(ranges.z[i])})
    filter_frac, jbounds = [], []
    for k, jt in enumerate(controller.joints):
        lt_max = float(ranges.lasttime_steps[k]) * h
        boost = 1.0 + jt.filter.B * lt_max
        if boost >= 2.0 ** (31 - FG1) / settings.headroom:
            raise UserError(f"fixed point: joint {jt.name}: filter gain (1 + B*lasttime) reaches {boost:.3g} "
                            f"(B = {jt.filter.B:g}, longest spike interval {lt_max:.3g} s): beyond Q{FG1}")
        gain_sum = sum(abs(g) for _, g in jt.terms)
        candidates = {"spike sum": max(gain_sum, float(ranges.s[k])), "x": float(ranges.x[k]),
                      "y": float(ranges.y[k]), "gain * (1 + B*lasttime)": gain_sum * boost}
        culprit = max(candidates, key=candidates.get)
        bits = _frac_bits(candidates[culprit], settings.headroom)
        if bits < settings.min_filter_bits:
            raise UserError(f"fixed point cannot hold joint {jt.name}'s filter: its {culprit} reaches "
                            f"{candidates[culprit]:.3g}, leaving {bits} fraction bits (at least "
                            f"{settings.min_filter_bits} needed)")
        filter_frac.append(bits)
        jbounds.append({"joint": jt.name, "frac": bits, "limited_by": culprit, "magnitude": candidates[culprit],
                        "lasttime_max_steps": int(ranges.lasttime_steps[k])})
    return Scales(v_frac, g_frac, filter_frac, bounds, jbounds)


def _driver(i: int, net, w: np.ndarray, g_max: float) -> str:
    """The parameter that contributes most to v's per-step drive h*(a + I + g d)."""
    h = net.h
    a, d = net.params()[i, 1], net.params()[i, 4]
    terms = {f"parameter a = {a:.3g}": abs(h * a), f"parameter d = {d:.3g}": abs(g_max * d)}
    for j in np.flatnonzero(w[:, i]):
        terms[f"weight {w[j, i]:.3g} from {net.names[j]}"] = abs(h * w[j, i])
    top = max(terms, key=terms.get)
    return f"driven by {top}, range of h*(a + I + g d) up to {sum(terms.values()):.3g}"


def _describe(culprit: str, i: int, net, w: np.ndarray) -> str:
    if culprit == "h*a + sum|h*w|":
        j = int(np.argmax(np.abs(w[:, i])))
        return f"its coupling input (largest weight {w[j, i]:.3g} from {net.names[j]}, times h)"
    if culprit == "d":
        return f"parameter d = {net.params()[i, 4]:.3g}"
    return {"v": "its membrane potential v", "h*(a+I)": "h*(a + I)", "h*g*d": "h*g*d", "z*v": "h*(b + g)*v",
            "e": "the RK4 drive h*(a + I + g d) - h*(b + g)*v", "vthresh": "vthresh", "c": "c"}[culprit]
