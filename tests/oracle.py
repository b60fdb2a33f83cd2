"""A deliberately plain, slow reference simulator of the thesis' IFA/IFA2 networks.

Written from the model's description (SPEC section 2, thesis Figures 11 and 17),
separately from `cpg.sim.kernel`: one Python object per neuron, lists, no numpy, no
batching, no shared-neuron shortcut, no early exit. The differential tests require
the kernel to produce exactly the spikes this produces.
"""

from __future__ import annotations

import math


class PlainNeuron:
    def __init__(self, vthresh, a, b, ginc, d, tau, c, t_reset):
        self.vthresh, self.a, self.b, self.ginc = vthresh, a, b, ginc
        self.d, self.tau, self.c, self.t_reset = d, tau, c, t_reset
        self.v = 0.0
        self.g = 0.0
        self.t_fire = 0.0
        self.output_on = False  # True while this neuron's spike signal is being sent

    def dvdt(self, v, g, current):
        return self.a + current - self.b * v - g * (v - self.d)

    def dgdt(self, g):
        return -g / self.tau

    def rk4(self, fn, x, h):
        k1 = fn(x)
        k2 = fn(x + 0.5 * h * k1)
        k3 = fn(x + 0.5 * h * k2)
        k4 = fn(x + h * k3)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def step(self, current, h, integrator):
        if integrator == "split":
            g_frozen = self.g
            new_v = self.rk4(lambda v: self.dvdt(v, g_frozen, current), self.v, h)
            new_g = self.rk4(self.dgdt, self.g, h)
        else:
            v, g = self.v, self.g
            k1, l1 = self.dvdt(v, g, current), self.dgdt(g)
            k2, l2 = self.dvdt(v + 0.5 * h * k1, g + 0.5 * h * l1, current), self.dgdt(g + 0.5 * h * l1)
            k3, l3 = self.dvdt(v + 0.5 * h * k2, g + 0.5 * h * l2, current), self.dgdt(g + 0.5 * h * l2)
            k4, l4 = self.dvdt(v + h * k3, g + h * l3, current), self.dgdt(g + h * l3)
            new_v = v + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            new_g = g + (h / 6.0) * (l1 + 2.0 * l2 + 2.0 * l3 + l4)
        self.t_fire = self.t_fire + h
        fired = new_v > self.vthresh
        if fired:
            new_v = self.c
            new_g = new_g + self.ginc
            self.t_fire = 0.0
        if self.t_fire > self.t_reset:
            new_g = 0.0
        self.v, self.g = new_v, new_g
        self.output_on = fired
        return fired


def run(neurons, links, n_steps, h=0.002, order="gauss-seidel", integrator="split"):
    """neurons: list of dicts with vthresh,a,b,ginc,d,tau,c,t_reset (None = IFA);
    links: list of (source_index, target_index, weight).

    Returns (spikes, v_trace, g_trace): spikes is a list of (step, neuron) in time order.
    """
    cells = []
    for p in neurons:
        t_reset = math.inf if p.get("t_reset") is None else p["t_reset"]
        cells.append(PlainNeuron(p["vthresh"], p["a"], p["b"], p["ginc"], p["d"], p["tau"], p.get("c", 0.0), t_reset))
    incoming = {i: {} for i in range(len(cells))}
    for source, target, weight in links:
        incoming[target][source] = incoming[target].get(source, 0.0) + weight
    spikes, v_trace, g_trace = [], [], []
    for step in range(n_steps):
        previous = [cell.output_on for cell in cells]
        for i, cell in enumerate(cells):
            current = 0.0
            for j in sorted(incoming[i]):
                if order == "gauss-seidel":
                    on = cells[j].output_on  # already this step's value for j < i
                else:
                    on = previous[j]
                if on:
                    current += incoming[i][j]
            if cell.step(current, h, integrator):
                spikes.append((step, i))
        v_trace.append([cell.v for cell in cells])
        g_trace.append([cell.g for cell in cells])
    return spikes, v_trace, g_trace
