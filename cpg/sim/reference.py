"""The readable specification: IFA/IFA2 networks and the readout in plain Python.

Written from the model's description (docs/model.md#the-neuron, thesis Figures 11 and 17), apart
from the numba kernel: one Python object per neuron, no batching, no shared-neuron
shortcut, no early exit. The kernel, the numba controller backend and the generated C
must produce exactly what this produces in float64 (tests compare them). A `dtype`
parameter runs the same equations in float32, the precision a firmware would use.

Per update (step h) of neuron i, in update order:
    I = sum of the weights of the linked sources whose output is on
        (gauss-seidel: sources before i already updated in this step; jacobi: all from the last step),
        then + the neuron's external current (0 unless set: the closed loop's sensor input)
    split:  v' = RK4(dv/dt with g frozen), g' = RK4(dg/dt)     joint: RK4 on (v, g) together
    t_fire += h;  v' > vthresh -> v' = c, g' += ginc, t_fire = 0, output on for this step
    t_fire > t_reset -> g' = 0                                   (IFA2; plain IFA has t_reset = inf)
"""

from __future__ import annotations

import math

import numpy as np

from cpg.errors import UserError
from cpg.model.controller import ControllerState
from cpg.model.network import DEFAULT_H
from cpg.sim.instance import InstanceBase, diverged_error


class PlainNeuron:
    def __init__(self, vthresh, a, b, ginc, d, tau, c, t_reset, dtype=np.float64):
        T = np.dtype(dtype).type
        self.T = T
        self.vthresh, self.a, self.b, self.ginc = T(vthresh), T(a), T(b), T(ginc)
        self.d, self.tau, self.c, self.t_reset = T(d), T(tau), T(c), T(t_reset)
        self.half, self.two, self.six = T(0.5), T(2.0), T(6.0)
        self.v = T(0.0)
        self.g = T(0.0)
        self.t_fire = T(0.0)
        self.output_on = False  # True while this neuron's spike signal is being sent
        self.finite = True

    def dvdt(self, v, g, current):
        return self.a + current - self.b * v - g * (v - self.d)

    def dgdt(self, g):
        return -g / self.tau

    def rk4(self, fn, x, h):
        k1 = fn(x)
        k2 = fn(x + self.half * h * k1)
        k3 = fn(x + self.half * h * k2)
        k4 = fn(x + h * k3)
        return x + (h / self.six) * (k1 + self.two * k2 + self.two * k3 + k4)

    def step(self, current, h, integrator):
        if integrator == "split":
            g_frozen = self.g
            new_v = self.rk4(lambda v: self.dvdt(v, g_frozen, current), self.v, h)
            new_g = self.rk4(self.dgdt, self.g, h)
        else:
            v, g, half, two = self.v, self.g, self.half, self.two
            k1, l1 = self.dvdt(v, g, current), self.dgdt(g)
            k2, l2 = self.dvdt(v + half * h * k1, g + half * h * l1, current), self.dgdt(g + half * h * l1)
            k3, l3 = self.dvdt(v + half * h * k2, g + half * h * l2, current), self.dgdt(g + half * h * l2)
            k4, l4 = self.dvdt(v + h * k3, g + h * l3, current), self.dgdt(g + h * l3)
            new_v = v + (h / self.six) * (k1 + two * k2 + two * k3 + k4)
            new_g = g + (h / self.six) * (l1 + two * l2 + two * l3 + l4)
        self.finite = math.isfinite(new_v) and math.isfinite(new_g)  # checked before the reset hides an overflow
        self.t_fire = self.t_fire + h
        fired = bool(new_v > self.vthresh)
        if fired:
            new_v = self.c
            new_g = new_g + self.ginc
            self.t_fire = self.T(0.0)
        if self.t_fire > self.t_reset:
            new_g = self.T(0.0)
        self.v, self.g = new_v, new_g
        self.output_on = fired
        return fired


class PlainNetwork:
    """Neurons, their incoming links and one `update()` per step, as the thesis' loop."""

    def __init__(self, neurons, links, h=DEFAULT_H, order="gauss-seidel", integrator="split", dtype=np.float64):
        self.T = np.dtype(dtype).type
        self.cells = []
        for p in neurons:
            t_reset = math.inf if p.get("t_reset") is None else p["t_reset"]
            self.cells.append(PlainNeuron(p["vthresh"], p["a"], p["b"], p["ginc"], p["d"], p["tau"], p.get("c", 0.0),
                                          t_reset, dtype))
        summed = {i: {} for i in range(len(self.cells))}
        for source, target, weight in links:
            summed[target][source] = summed[target].get(source, 0.0) + weight
        self.incoming = [[(j, self.T(summed[i][j])) for j in sorted(summed[i])] for i in range(len(self.cells))]
        self.external = [self.T(0.0)] * len(self.cells)  # external current per neuron, added to the coupling sum
        self.h, self.order, self.integrator = self.T(h), order, integrator

    def update(self) -> list[bool]:
        """One step of every neuron in file order; returns who fired."""
        previous = [cell.output_on for cell in self.cells]
        fired = []
        for i, cell in enumerate(self.cells):
            current = self.T(0.0)
            for j, weight in self.incoming[i]:
                on = self.cells[j].output_on if self.order == "gauss-seidel" else previous[j]
                if on:
                    current += weight
            current = current + self.T(self.external[i])
            fired.append(cell.step(current, self.h, self.integrator))
        return fired


def run(neurons, links, n_steps, h=DEFAULT_H, order="gauss-seidel", integrator="split", dtype=np.float64):
    """neurons: list of dicts with vthresh,a,b,ginc,d,tau,c,t_reset (None = IFA);
    links: list of (source_index, target_index, weight).

    Returns (spikes, v_trace, g_trace): spikes is a list of (step, neuron) in time order.
    """
    net = PlainNetwork(neurons, links, h, order, integrator, dtype)
    spikes, v_trace, g_trace = [], [], []
    for step in range(n_steps):
        for i, fired in enumerate(net.update()):
            if fired:
                spikes.append((step, i))
        v_trace.append([cell.v for cell in net.cells])
        g_trace.append([cell.g for cell in net.cells])
    return spikes, v_trace, g_trace


class PlainFilter:
    """One joint's two-stage low-pass (cpg.readout.filter), one sample per call."""

    def __init__(self, h, fc1, fc2, A, B, dtype=np.float64):
        T = np.dtype(dtype).type
        self.T, self.h, self.fc1, self.A, self.B = T, T(h), T(fc1), T(A), T(B)
        self.one, self.two_pi = T(1.0), T(2.0) * T(math.pi)
        self.alpha2 = self.h / (self.one / (self.two_pi * T(fc2)) + self.h)
        self.x = self.y = self.lasttime = self.tspike = T(0.0)

    def sample(self, s):
        if s != 0:
            self.lasttime = self.tspike
            self.tspike = self.T(0.0)
        else:
            self.tspike = self.tspike + self.h
        rc1 = (self.one + self.A * self.lasttime) / (self.two_pi * self.fc1)
        alpha1 = self.h / (rc1 + self.h)
        self.x = alpha1 * s * (self.one + self.B * self.lasttime) + (self.one - alpha1) * self.x
        self.y = self.alpha2 * self.x + (self.one - self.alpha2) * self.y
        return self.y


class ReferenceInstance(InstanceBase):
    """A controller run tick by tick by the plain-Python equations above (`backend="reference"`)."""

    def __init__(self, controller, dtype="float64"):
        self.T = np.dtype(dtype).type
        self.dtype = np.dtype(dtype)
        net = controller.network
        index = {name: i for i, name in enumerate(net.names)}
        neurons = [{f: getattr(nrn, f) for f in ("vthresh", "a", "b", "ginc", "d", "tau", "c", "t_reset")}
                   for nrn in net.neurons]
        links = [(index[c.source], index[c.target], c.weight) for c in net.connections]
        self.net = PlainNetwork(neurons, links, net.h, net.order, net.integrator, dtype)
        self.i_ext = np.zeros(net.n, dtype=self.dtype)  # external current per neuron (as NumbaInstance.i_ext)
        T = self.T
        self.joints = []
        for j in controller.joints:
            lo, hi = T(j.range_deg[0]), T(j.range_deg[1])
            self.joints.append({
                "terms": [(index[n], T(g)) for n, g in j.terms],
                "filter": PlainFilter(net.h, j.filter.fc1, j.filter.fc2, j.filter.A, j.filter.B, dtype),
                "lo": lo, "half": (hi - lo) / T(2.0), "positive": T(j.positive), "negative": T(j.negative),
                "limits": (T(j.limits_deg[0]), T(j.limits_deg[1])),
            })
        self.steps_per_tick = controller.steps_per_tick
        self.step = 0
        super().__init__(controller)

    def _advance(self, n_ticks):
        S, n, J = self.steps_per_tick, len(self.net.cells), len(self.joints)
        if np.shape(self.i_ext) != (n,):
            raise UserError(f"i_ext: one external current per neuron ({n}), got shape {np.shape(self.i_ext)}")
        self.net.external = [self.T(x) for x in self.i_ext]
        raster = np.zeros((n_ticks * S, n), dtype=np.uint8)
        angles = np.zeros((n_ticks, J), dtype=self.dtype)
        commands = np.zeros((n_ticks, J), dtype=self.dtype)
        zero = self.T(0.0)
        for k in range(n_ticks * S):
            fired = self.net.update()
            for i, cell in enumerate(self.net.cells):
                if not cell.finite:
                    return self._diverged(self.step, i)
                raster[k, i] = fired[i]
            for jt in self.joints:
                s = zero
                for i, gain in jt["terms"]:
                    s = s + gain * (self.T(1.0) if fired[i] else zero)
                jt["filter"].sample(s)
            self.step += 1
            if (k + 1) % S == 0:
                tick = k // S
                for c, jt in enumerate(self.joints):
                    y = jt["filter"].y
                    angle = jt["lo"] + jt["half"] + jt["half"] * (y / (jt["positive"] if y >= 0 else jt["negative"]))
                    angles[tick, c] = angle
                    commands[tick, c] = min(max(angle, jt["limits"][0]), jt["limits"][1])
        return raster, angles, commands

    def _diverged(self, step, neuron):
        raise diverged_error(self.controller, step, neuron)

    def state(self):
        cells = self.net.cells
        filters = [jt["filter"] for jt in self.joints]
        return ControllerState(
            self.step,
            np.array([c.v for c in cells], dtype=np.float64), np.array([c.g for c in cells], dtype=np.float64),
            np.array([c.t_fire for c in cells], dtype=np.float64), np.array([c.output_on for c in cells], dtype=bool),
            *(np.array([getattr(f, k) for f in filters], dtype=np.float64) for k in ("x", "y", "lasttime", "tspike")),
        )

    def restore(self, state):
        T = self.T
        self.step = int(state.step)
        for i, c in enumerate(self.net.cells):
            c.v, c.g, c.t_fire, c.output_on = T(state.v[i]), T(state.g[i]), T(state.t_fire[i]), bool(state.out[i])
        for k, jt in enumerate(self.joints):
            f = jt["filter"]
            f.x, f.y, f.lasttime, f.tspike = T(state.x[k]), T(state.y[k]), T(state.lasttime[k]), T(state.tspike[k])
