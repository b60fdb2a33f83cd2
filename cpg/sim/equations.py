"""The model's equations, written once: every compiled engine calls these functions.

Neuron i of n (the IFA model of thesis section 7.3, after Izhikevich 2004; IFA2's t_reset rule of
section 9.2; docs/model.md#the-neuron):

    I_i   = sum_{j linked to i, j on} w_{j->i}  +  i_ext_i          (`input_current`)
    dv/dt = a + I - b v - g (v - d)                                 (`dv_dt`)
    dg/dt = -g / tau                                                (`dg_dt`)

integrated over one step h by fourth-order Runge-Kutta (section 7.2) with I held constant over
the step (`rk4_step`): ``split`` is the thesis' IFA function (Figure 11): RK4 on v with g frozen at
its start-of-step value, then RK4 on g alone; ``joint`` is classical RK4 on the pair (v, g). Then
(`fire`, Figure 11 and Figure 17's CPGFRAMEWORK2):

    t_fire += h
    v > vthresh  ->  v = c,  g += ginc,  t_fire = 0,  the neuron's outputs are on for this step
    t_fire > t_reset  ->  g = 0                                      (IFA2; plain IFA: t_reset = inf)

The readout's two-stage low-pass (thesis chapter 11, Figure 29; docs/model.md#the-filter) is
`filter_step`, built from `rc_stages` and `constant_alpha`.

Who calls them: the batched GA kernel (`cpg.sim.kernel`), the numba controller backend
(`cpg.sim.stepper`), the streaming simulator (`cpg.sim.stream`), the fixed-point range analysis
(`cpg.firmware.ranges`), the RK4 check and the stepped-input demo (`cpg.protocols.half_centre`),
the batched filter (`cpg.readout.filter`) and the human fitness' fused readout
(`cpg.protocols.human.fitness`: `rc_stages`, `constant_alpha`). The plain-Python oracle (`cpg.sim.reference`) is written apart on
purpose: the tests compare every engine with it bit for bit in float64.

Floating point. Each function is the oracle's expression, operation for operation and in the same
order (no fast-math, no FMA contraction: numba's defaults), so an engine that calls them gives the
oracle's bits. Literals come in as arguments (``half``, ``sixth``, ``two``, ``zero``, ``one``) so
that the float32 backend stays float32 throughout. `input_current` adds the external current to
the synaptic sum; with ``external = 0.0`` it returns the sum's bits unchanged: the sum starts from
+0.0 and adds non-zero weights, so it is never -0.0 (the one value that x + 0.0 changes).

Numba: every function is ``inline="always"`` (inlined into the caller's LLVM code, so the lane
loop of the GA kernel still vectorises) and ``cache=True``. Numba's on-disk cache does not notice
a change in a function another module inlined: after editing this file, clear the caches
(``find cpg -name __pycache__ -exec rm -r {} +``) or set ``NUMBA_CACHE_DIR`` to a fresh directory.
"""

from __future__ import annotations

import math

import numba as nb

#: 2 pi as the filter multiplies it (2.0 * math.pi, exact in binary)
TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, inline="always", error_model="numpy")
def input_current(synaptic, external):  # pragma: no cover - compiled
    """The current I in dv/dt: the summed synaptic weights plus an external (sensor) current.

    The GA kernel and the streaming simulator pass 0.0 (open loop); the controller backends pass the
    sensor inputs' currents (`cpg.model.inputs.input_currents`, docs/controller.md).
    """
    return synaptic + external


@nb.njit(cache=True, inline="always", error_model="numpy")
def dv_dt(v, g, a, b, d, inp):  # pragma: no cover - compiled
    """dv/dt = a + I - b v - g (v - d)."""
    return a + inp - b * v - g * (v - d)


@nb.njit(cache=True, inline="always", error_model="numpy")
def dg_dt(g, tau):  # pragma: no cover - compiled
    """dg/dt = -g / tau."""
    return -g / tau


@nb.njit(cache=True, inline="always", error_model="numpy")
def rk4_step(split, v0, g0, a, b, d, tau, inp, h, half, sixth, two):  # pragma: no cover - compiled
    """One RK4 step of (v, g) with the current ``inp`` held: returns (v, g) before threshold and reset.

    ``split``: v's RK4 with g frozen at g0, then g's own RK4 (Figure 11); else RK4 on the pair.
    ``half`` = 0.5 h, ``sixth`` = h / 6 and ``two`` = 2, in the caller's float type.
    """
    if split:
        k1 = dv_dt(v0, g0, a, b, d, inp)
        k2 = dv_dt(v0 + half * k1, g0, a, b, d, inp)
        k3 = dv_dt(v0 + half * k2, g0, a, b, d, inp)
        k4 = dv_dt(v0 + h * k3, g0, a, b, d, inp)
        l1 = dg_dt(g0, tau)
        l2 = dg_dt(g0 + half * l1, tau)
        l3 = dg_dt(g0 + half * l2, tau)
        l4 = dg_dt(g0 + h * l3, tau)
    else:
        k1 = dv_dt(v0, g0, a, b, d, inp)
        l1 = dg_dt(g0, tau)
        k2 = dv_dt(v0 + half * k1, g0 + half * l1, a, b, d, inp)
        l2 = dg_dt(g0 + half * l1, tau)
        k3 = dv_dt(v0 + half * k2, g0 + half * l2, a, b, d, inp)
        l3 = dg_dt(g0 + half * l2, tau)
        k4 = dv_dt(v0 + h * k3, g0 + h * l3, a, b, d, inp)
        l4 = dg_dt(g0 + h * l3, tau)
    return v0 + sixth * (k1 + two * k2 + two * k3 + k4), g0 + sixth * (l1 + two * l2 + two * l3 + l4)


@nb.njit(cache=True, inline="always", error_model="numpy")
def fire(v, g, t_fire, h, vthresh, c, ginc, t_reset, zero):  # pragma: no cover - compiled
    """After the RK4 step: t_fire grows by h, threshold and reset, then IFA2's t_reset rule.

    Returns (v, g, t_fire, spiked). t_fire grows by repeated addition of h, as the thesis' MATLAB
    did, so the t_reset comparison sees the rounding the thesis saw.
    """
    t_fire = t_fire + h
    spiked = v > vthresh
    if spiked:
        v = c
        g = g + ginc
        t_fire = zero
    if t_fire > t_reset:
        g = zero
    return v, g, t_fire, spiked


@nb.njit(cache=True, inline="always", error_model="numpy")
def filter_step(s, h, fc1, A, B, alpha2, x, y, lasttime, tspike, zero, one, two_pi):  # pragma: no cover - compiled
    """One sample ``s`` of the two-stage filter: returns (x, y, lasttime, tspike).

    A non-zero sample is a spike of the input: the interval bookkeeping comes first, so the sample
    that ends an interval already sees the new ``lasttime``. ``alpha2`` is `constant_alpha` of fc2.
    """
    if s != zero:
        lasttime = tspike
        tspike = zero
    else:
        tspike += h
    rc1 = (one + A * lasttime) / (two_pi * fc1)
    alpha1 = h / (rc1 + h)
    x, y = rc_stages(s, one + B * lasttime, alpha1, alpha2, x, y, one)
    return x, y, lasttime, tspike


@nb.njit(cache=True, inline="always", error_model="numpy")
def rc_stages(s, gain, alpha1, alpha2, x, y, one):  # pragma: no cover - compiled
    """The two RC stages on one sample: returns (x, y). With A = B = 0 the gain is 1 and alpha1
    is `constant_alpha(h, fc1)` at every sample, so a caller can hoist both out of its loop."""
    x = alpha1 * s * gain + (one - alpha1) * x
    y = alpha2 * x + (one - alpha2) * y
    return x, y


@nb.njit(cache=True, inline="always", error_model="numpy")
def constant_alpha(h, fc, one, two_pi):  # pragma: no cover - compiled
    """A stage's coefficient h / (RC + h) when its RC is the constant 1 / (2 pi fc): always the
    second stage's, and the first stage's when A = 0 (then (1 + A lasttime) is exactly 1)."""
    return h / (one / (two_pi * fc) + h)
