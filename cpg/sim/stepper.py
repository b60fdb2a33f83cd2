"""The numba controller backend: one network advanced update by update, with its readout.

The neuron step and the filter step are `cpg.sim.equations`' (the model's one copy), and the
scaling is `cpg.readout.scaling`'s expression, so in float64 this backend, the reference and the
batched GA kernel give identical bits (tests/test_controller.py). In float32 every operation
stays float32 (the constants come in typed), and it equals the float32 reference bit for bit. It
keeps its state in arrays between calls, so a run can stop after any tick and go on later.
`NumbaInstance.i_ext` is each neuron's external current (`equations.input_current`), 0 unless a
caller sets it: the seam through which sensor inputs enter the neuron equation.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from cpg.errors import UserError
from cpg.model.controller import ControllerState
from cpg.model.network import (
    COL_A, COL_B, COL_C, COL_D, COL_GINC, COL_T_RESET, COL_TAU, COL_VTHRESH, GAUSS_SEIDEL, INTEGRATOR_CODES,
    ORDER_CODES, SPLIT,
)
from cpg.sim.instance import InstanceBase, diverged_error
from cpg.sim.equations import constant_alpha, filter_step, fire, input_current, rk4_step


@nb.njit(cache=True, error_model="numpy")
def _advance(n_ticks, S, h, order, integrator, par, sources, n_sources, w_in, i_ext,
             term_idx, term_gain, n_terms, filt, scale,
             v, g, t_fire, out, fx, fy, flast, fspike, raster, angles, commands, diverged, v_tr, g_tr,
             consts):  # pragma: no cover
    # every literal comes from `consts` in the state's dtype, so float32 runs stay float32
    c_half, c_six, two, zero, one, two_pi = consts[0], consts[1], consts[2], consts[3], consts[4], consts[5]
    n = par.shape[0]
    J = term_idx.shape[0]
    half = c_half * h
    sixth = h / c_six
    prev = np.zeros(n, dtype=np.bool_)
    for k in range(n_ticks * S):
        for i in range(n):
            prev[i] = out[i]
        for i in range(n):
            x = zero
            for s_ in range(n_sources[i]):
                j = sources[i, s_]
                on = out[j] if (order == GAUSS_SEIDEL and j < i) else prev[j]
                if on:
                    x += w_in[i, s_]
            v1, g1 = rk4_step(integrator == SPLIT, v[i], g[i], par[i, COL_A], par[i, COL_B], par[i, COL_D], par[i, COL_TAU],
                              input_current(x, i_ext[i]), h, half, sixth, two)
            if not (math.isfinite(v1) and math.isfinite(g1)):
                diverged[0] = k
                diverged[1] = i
                return k
            v1, g1, tf, spk = fire(v1, g1, t_fire[i], h, par[i, COL_VTHRESH], par[i, COL_C], par[i, COL_GINC],
                                   par[i, COL_T_RESET], zero)
            v[i] = v1
            g[i] = g1
            t_fire[i] = tf
            out[i] = spk
            raster[k, i] = 1 if spk else 0
            if v_tr.shape[0] > 0:
                v_tr[k, i] = v1
                g_tr[k, i] = g1
        for c in range(J):
            s = zero
            for m in range(n_terms[c]):
                s += term_gain[c, m] * (one if raster[k, term_idx[c, m]] else zero)
            fx[c], fy[c], flast[c], fspike[c] = filter_step(
                s, h, filt[c, 0], filt[c, 2], filt[c, 3], filt[c, 4], fx[c], fy[c], flast[c], fspike[c], zero, one, two_pi)
        if (k + 1) % S == 0:
            tick = k // S
            for c in range(J):
                y = fy[c]
                lo = scale[c, 0]
                half_range = (scale[c, 1] - lo) / two
                divisor = scale[c, 2] if y >= 0 else scale[c, 3]
                angle = lo + half_range + half_range * (y / divisor)
                angles[tick, c] = angle
                commands[tick, c] = min(max(angle, scale[c, 4]), scale[c, 5])
    return -1


class NumbaInstance(InstanceBase):
    """`backend="numba"`: compiled; float64, or float32 with every operation in float32."""

    def __init__(self, controller, dtype="float64"):
        self.dtype = np.dtype(dtype)
        T = self.dtype.type
        net = controller.network
        self.n, self.J = net.n, len(controller.joints)
        self.par = np.ascontiguousarray(net.params())
        w = net.weights()
        linked = w != 0
        self.n_sources = linked.sum(axis=0).astype(np.int64)
        self.sources = np.zeros((self.n, max(1, int(self.n_sources.max()))), dtype=np.int64)
        self.w_in = np.zeros(self.sources.shape)
        for i in range(self.n):
            src = np.flatnonzero(linked[:, i])
            self.sources[i, :src.size] = src
            self.w_in[i, :src.size] = w[src, i]
        index = {name: i for i, name in enumerate(net.names)}
        width = max(len(j.terms) for j in controller.joints)
        self.term_idx = np.zeros((self.J, width), dtype=np.int64)
        self.term_gain = np.zeros((self.J, width))
        self.n_terms = np.array([len(j.terms) for j in controller.joints], dtype=np.int64)
        self.filt = np.zeros((self.J, 5))
        self.scale = np.zeros((self.J, 6))
        for c, j in enumerate(controller.joints):
            for m, (neuron, gain) in enumerate(j.terms):
                self.term_idx[c, m] = index[neuron]
                self.term_gain[c, m] = gain
            f = j.filter
            self.filt[c] = (f.fc1, f.fc2, f.A, f.B, 0.0)
            self.scale[c] = (*j.range_deg, j.positive, j.negative, *j.limits_deg)
        self.consts = np.array([0.5, 6.0, 2.0, 0.0, 1.0, 0.0], dtype=self.dtype)
        self.consts[5] = T(2.0) * T(math.pi)
        self.h = T(net.h)
        for name in ("par", "w_in", "term_gain", "filt", "scale"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=self.dtype))
        self.filt[:, 4] = [constant_alpha(self.h, fc2, T(1.0), self.consts[5]) for fc2 in self.filt[:, 1]]
        self.i_ext = np.zeros(self.n, dtype=self.dtype)  # external current per neuron (equations.input_current)
        self.order = ORDER_CODES[net.order]
        self.integrator = INTEGRATOR_CODES[net.integrator]
        super().__init__(controller)

    def _advance(self, n_ticks, traces=False):
        S = self.controller.steps_per_tick
        raster = np.zeros((n_ticks * S, self.n), dtype=np.uint8)
        v_tr = np.zeros((n_ticks * S if traces else 0, self.n), dtype=self.dtype)
        g_tr = np.zeros_like(v_tr)
        angles = np.zeros((n_ticks, self.J), dtype=self.dtype)
        commands = np.zeros((n_ticks, self.J), dtype=self.dtype)
        diverged = np.full(2, -1, dtype=np.int64)
        i_ext = np.ascontiguousarray(self.i_ext, dtype=self.dtype)  # a caller may assign any array: one layout compiled
        if i_ext.shape != (self.n,):
            raise UserError(f"i_ext: one external current per neuron ({self.n}), got shape {i_ext.shape}")
        stopped = _advance(n_ticks, S, self.h, self.order, self.integrator, self.par, self.sources,
                           self.n_sources, self.w_in, i_ext, self.term_idx, self.term_gain, self.n_terms, self.filt, self.scale,
                           self.v, self.g, self.t_fire, self.out, self.fx, self.fy, self.flast, self.fspike,
                           raster, angles, commands, diverged, v_tr, g_tr, self.consts)
        if stopped >= 0:
            raise diverged_error(self.controller, self.step + int(diverged[0]), int(diverged[1]))
        self.step += n_ticks * S
        if traces:
            self.traces = (v_tr, g_tr)
        return raster, angles, commands

    def state(self) -> ControllerState:
        f64 = [np.array(a, dtype=np.float64) for a in (self.v, self.g, self.t_fire, self.fx, self.fy, self.flast, self.fspike)]
        return ControllerState(self.step, *f64[:3], self.out.copy(), *f64[3:])

    def restore(self, state: ControllerState) -> None:
        self.step = int(state.step)
        self.v, self.g, self.t_fire = (np.array(a, dtype=self.dtype) for a in (state.v, state.g, state.t_fire))
        self.out = np.array(state.out, dtype=np.bool_)
        self.fx, self.fy, self.flast, self.fspike = (
            np.array(a, dtype=self.dtype) for a in (state.x, state.y, state.lasttime, state.tspike))
