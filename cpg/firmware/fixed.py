"""Fixed-point scales for the C core, chosen per quantity from simulated ranges.

The evolved parameters span 1e-3 .. 1e9, so no single Q format fits. Each neuron gets
its own format for v (and for everything added to v: h a, the coupling weights times h,
G d, z v): the most fraction bits that keep the largest magnitude the run reached, times
the headroom, inside int32. Dimensionless quantities have fixed formats: z = h (b + g),
the G used in products and W = P(z) - 1 in Q24 (|z| < 4; RK4 itself is unstable beyond
z = 2.79), 1 - (the decay factor of g) in Q32, the filter coefficients in Q30 (G = h g itself
is stored per neuron in Q25 .. Q55, its increments h*ginc can be ~1e-5), the filter's input
gain in Q24. The product shifts are 24 and 32 (whole bytes) and z, W and the Horner terms of
P fit 24 bits while z < 0.5, which is what makes the AVR's multiply cheap (docs/firmware.md).
Each joint's filter (spike sum, x, y) gets its own format the same way. Everything is a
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
FZ = 24  # z, the G of the products, W = P(z) - 1 and P's Horner terms
FD = 32  # 1 - (g's RK4 decay factor per update)
FA = 30  # filter alpha
FG1 = 24  # filter gain1 = alpha1 (1 + B lasttime)
Z_LIMIT = 4.0  # largest |z| = h (b + g) accepted: RK4 is unstable beyond 2.79; Q24 holds P's Horner terms
SIXTH_Z = round(2**FZ / 6)  # the core's SIXTH_Z and TWENTYFOURTH_Z
TWENTYFOURTH_Z = round(2**FZ / 24)
ANGLE_FRAC = 16  # commands: Q16.16 degrees
MAX_FRAC = 28  # more fraction bits than this buys nothing for v or the filter
MAX_G_FRAC = FZ + 31  # the core shifts G by g_frac - FZ <= 31 bits
LASTTIME_MAX_STEPS = 65535  # the core's spike-interval counters are uint16_t, saturating


@dataclass(frozen=True)
class FixedSettings:
    """headroom: factor between the largest simulated magnitude and the int32 limit;
    min_v_resolution: the smallest v step (2^-frac) allowed, as a fraction of vthresh - c;
    min_filter_bits: fewest fraction bits of a joint's filter format;
    min_headroom: where `headroom` leaves v fewer fraction bits than `min_v_resolution` needs, the
    neuron's v headroom shrinks to what leaves them, refused below this (manifest: ``v_headroom``)."""

    headroom: float = 4.0
    min_v_resolution: float = 1e-3
    min_filter_bits: int = 12
    min_headroom: float = 1.0

    def __post_init__(self) -> None:
        if not (isinstance(self.headroom, (int, float)) and math.isfinite(self.headroom) and self.headroom >= 1):
            raise UserError(f"fixed point: headroom must be a finite number >= 1, got {self.headroom!r}")
        if not (isinstance(self.min_headroom, (int, float)) and 1 <= self.min_headroom <= self.headroom):
            raise UserError(f"fixed point: min_headroom must lie in [1, headroom = {self.headroom:g}], got {self.min_headroom!r}")
        if not (isinstance(self.min_v_resolution, (int, float)) and 0 < self.min_v_resolution < 1):
            raise UserError(f"fixed point: min_v_resolution must lie in (0, 1), got {self.min_v_resolution!r}")
        if isinstance(self.min_filter_bits, bool) or not isinstance(self.min_filter_bits, int) \
                or not 0 <= self.min_filter_bits <= MAX_FRAC:
            raise UserError(f"fixed point: min_filter_bits must be an integer in 0..{MAX_FRAC}, "
                            f"got {self.min_filter_bits!r}")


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


W_TABLE_SHIFT = 15  # W(z) table: z = i * 2^15 + f (Q24), i = 0 .. 256 covers 0 <= z < 0.5


def w_table() -> list[int]:
    """W(z) = P(z) - 1 = -z/2 + z^2/6 - z^3/24 at z = i / 512 (i = 0 .. 256), Q24, rounded half up, exactly."""
    from fractions import Fraction

    out = []
    for i in range(2 ** (FZ - 1 - W_TABLE_SHIFT) + 1):
        z = Fraction(i << W_TABLE_SHIFT, 1 << FZ)
        out.append(math.floor((-z / 2 + z**2 / 6 - z**3 / 24) * (1 << FZ) + Fraction(1, 2)))
    return out


W_TABLE = w_table()


INT32_MIN = -(2**31)


class Saturating:
    """The core's saturating int32 operations (firmware/core/cpg_fixed.h), counting how often they clamp."""

    def __init__(self) -> None:
        self.events = 0

    def sat(self, x: int) -> int:
        if x > INT32_MAX:
            self.events += 1
            return INT32_MAX
        if x < INT32_MIN:
            self.events += 1
            return INT32_MIN
        return x

    def mulq(self, a: int, b: int, s: int) -> int:
        """CPG_MULQ_SAT: round(a*b / 2^s) clamped to int32 (CPG_MULQ would keep the low 32 bits)."""
        return self.sat((a * b + (1 << (s - 1))) >> s)


def rk4_w_horner(z: int, ops: Saturating | None = None) -> int:
    """W = z (z (1/6 - z/24) - 1/2) for z in Q24 with the core's integer operations (outside the table)."""
    ops = ops or Saturating()
    w = SIXTH_Z - ops.mulq(TWENTYFOURTH_Z, z, FZ)
    w = ops.sat(ops.mulq(z, w, FZ) - (1 << (FZ - 1)))
    return ops.mulq(z, w, FZ)


def rk4_w(z: int, ops: Saturating | None = None) -> int:
    """W = P(z) - 1 for z in Q24 as the core computes it: linear interpolation in `W_TABLE` for
    0 <= z < 0.5 (at most 1.6e-7 = 2.7 LSB above the polynomial), the Horner form elsewhere."""
    if 0 <= z < 1 << (FZ - 1):
        i, f = z >> W_TABLE_SHIFT, z & ((1 << W_TABLE_SHIFT) - 1)
        t = W_TABLE[i]
        return t + (((W_TABLE[i + 1] - t) * f + (1 << (W_TABLE_SHIFT - 1))) >> W_TABLE_SHIFT)
    return rk4_w_horner(z, ops)


def neuron_step(k: dict, v: int, g: int, inp: int, ops: Saturating | None = None) -> tuple[int, int]:
    """(v', G') of one neuron's RK4 step before its threshold, as the core's cpg_neuron_step_sat computes it.

    k: the neuron's cpg_neuron_q_t fields (ha, hb, w0, d, decay, gz_half, gz_shift); v in its v format,
    g = G in its G format, inp = the summed h * weights. Every add and product that could leave int32
    saturates at its ends (counted in `ops.events`), as in the core; the decay of G cannot leave it."""
    ops = ops or Saturating()
    e = ops.sat(k["ha"] + inp)
    if g == 0:
        e = ops.sat(e - ops.mulq(v, k["hb"], FZ))
        w, gn = k["w0"], 0
    else:
        gz = ops.sat(g + k["gz_half"]) >> k["gz_shift"]
        z = k["hb"] + gz
        w = rk4_w(z, ops)
        e = ops.sat(e + ops.mulq(k["d"], gz, FZ))
        e = ops.sat(e - ops.mulq(v, z, FZ))
        gn = g - mulq(g, k["decay"], FD)
    return ops.sat(v + ops.sat(e + ops.mulq(e, w, FZ))), gn


def g_decay(h: float, tau: float) -> float:
    """1 - (RK4's factor for dg/dt = -g/tau over one step h): g' = g - g * g_decay."""
    y = h / tau
    return y - y**2 / 2 + y**3 / 6 - y**4 / 24


@dataclass(frozen=True)
class Scales:
    v_frac: list[int]  # per neuron
    g_frac: list[int]  # per neuron: G = h g
    filter_frac: list[int]  # per joint
    neuron_bound: list[dict]  # per neuron: the magnitudes that set v_frac
    joint_bound: list[dict]

    def to_dict(self) -> dict:
        return {"z_frac": FZ, "decay_frac": FD, "filter_alpha_frac": FA, "filter_gain_frac": FG1, "angle_frac": ANGLE_FRAC,
                "v_frac": self.v_frac, "g_frac": self.g_frac, "filter_frac": self.filter_frac,
                "neurons": self.neuron_bound, "joints": self.joint_bound}


def choose_scales(controller, ranges: Ranges, settings: FixedSettings, i_ext_max: np.ndarray | None = None) -> Scales:
    """Per-neuron and per-joint formats, or a one-line UserError for what cannot fit.

    `i_ext_max`: per neuron the largest |external current| its sensor inputs can give (None: open loop);
    h times it joins the bound of the input term h*(a + I)."""
    net = controller.network
    if net.integrator != "split":
        raise UserError(f"controller {controller.name!r}: fixed point implements the split integrator only; "
                        f"this network uses {net.integrator!r} (export it as float32 or float64)")
    h = net.h
    params, w = net.params(), net.weights()
    v_frac, g_frac, bounds = [], [], []
    for i, name in enumerate(net.names):
        vth, a, b, ginc, d, tau, c, t_reset = params[i]
        if ranges.z[i] > Z_LIMIT:
            raise UserError(f"fixed point: neuron {name}: h*(b + g) reaches {ranges.z[i]:.3g} (b = {b:.6g}), "
                            f"beyond the {Z_LIMIT:g} the fixed-point RK4 step accepts")
        if not 0.0 <= g_decay(h, tau) < 0.5:
            raise UserError(f"fixed point: neuron {name}: tau = {tau:.6g} s makes g's decay per step "
                            f"({g_decay(h, tau):.3g}) leave [0, 0.5) (Q{FD})")
        worst_input = abs(h * a) + float(np.abs(h * w[:, i]).sum())
        if i_ext_max is not None:
            worst_input += h * float(i_ext_max[i])
        candidates = {
            "v": float(ranges.v[i]), "h*(a+I)": float(ranges.h_input[i]), "h*g*d": float(ranges.gd[i]),
            "z*v": float(ranges.zv[i]), "e": float(ranges.e[i]), "vthresh": abs(vth), "c": abs(c), "d": abs(d),
            "h*a + sum|h*w|": worst_input,
        }
        culprit = max(candidates, key=candidates.get)
        bits = _frac_bits(candidates[culprit], settings.headroom)
        needed = math.ceil(math.log2(1.0 / (settings.min_v_resolution * max(abs(vth - c), 1e-300))))
        headroom = settings.headroom
        if bits < needed:
            # resolution before headroom: a v beyond its format saturates and is counted, a coarse v is silently off
            # (docs/firmware.md, "Range run with inputs": 10 bits for 12 was 24 deg off float64 with 0 saturations)
            headroom = INT32_MAX / (candidates[culprit] * 2.0**needed)
            if headroom < settings.min_headroom:
                raise UserError(
                    f"fixed point cannot hold neuron {name}: {_describe(culprit, i, net, w)} reaches "
                    f"{candidates[culprit]:.3g} ({_driver(i, net, w, float(ranges.G[i]))}), which leaves {bits} "
                    f"fraction bits of int32 (headroom {settings.headroom:g}, {_frac_bits(candidates[culprit], settings.min_headroom)} "
                    f"at the least headroom {settings.min_headroom:g}); resolving vthresh - c = {vth - c:.3g} to "
                    f"{settings.min_v_resolution:g} needs {needed}")
            bits = needed
        v_frac.append(bits)
        # G = h g gets its own format (Q25 .. Q55): its increments h*ginc can be ~1e-5
        g_max = max(float(ranges.G[i]), abs(h * ginc))
        gbits = max(FZ + 1, min(MAX_G_FRAC, math.floor(math.log2(INT32_MAX / (max(g_max, 1e-300) * settings.headroom)))))
        g_frac.append(gbits)
        bounds.append({"neuron": name, "frac": bits, "g_frac": gbits, "limited_by": culprit,
                       "magnitude": candidates[culprit], "v_max": float(ranges.v[i]), "G_max": g_max,
                       "z_max": float(ranges.z[i]), **({"v_headroom": headroom} if headroom != settings.headroom else {})})
    filter_frac, jbounds = [], []
    for k, jt in enumerate(controller.joints):
        lt_max = float(ranges.lasttime_steps[k]) * h
        boost = 1.0 + jt.filter.B * lt_max
        if boost >= 2.0 ** (31 - FG1) / settings.headroom:
            raise UserError(f"fixed point: joint {jt.name}: filter gain (1 + B*lasttime) reaches {boost:.3g} "
                            f"(B = {jt.filter.B:g}, longest spike interval {lt_max:.3g} s): beyond Q{FG1}")
        # the core's gain1 = alpha1 (1 + B h n) in Q24 for every spike interval n it can count
        # (uint16_t, saturating): K (1 + B h n) / (1 + K + A h n) is monotonic in n, so its ends bound it
        k1 = 2 * math.pi * jt.filter.fc1 * h
        gain1 = max(k1 * (1 + jt.filter.B * h * n) / (1 + k1 + jt.filter.A * h * n) for n in (0, LASTTIME_MAX_STEPS))
        if gain1 >= 2.0 ** (31 - FG1):
            raise UserError(f"fixed point: joint {jt.name}: filter gain alpha1 (1 + B*lasttime) reaches {gain1:.3g} "
                            f"at the longest spike interval the core counts ({LASTTIME_MAX_STEPS} updates; "
                            f"A = {jt.filter.A:g}, B = {jt.filter.B:g}): beyond Q{FG1} (< {2 ** (31 - FG1)})")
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
