"""The filter design demonstration (rule canonical_filter_design, thesis Figures 30-34): the 1.5 Hz
half-centre's difference signal CPG1 - CPG2, its power spectrum over whole periods, the suggested
fc1, and the hip angle it gives with A = B = 0 and with the adaptive terms, with each one's ripple
at the servo tick and at every step. The script only draws the figure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from cpg.model.network import Network
from cpg.model.readout import FilterParams
from cpg.model.topologies import HIP_RANGE_DEG
from cpg.protocols.half_centre import hco_cycles
from cpg.readout.filter import lowpass, power_spectrum, ripple, scale, suggest_fc1
from cpg.sim.kernel import simulate


@dataclass(frozen=True)
class FilterDesign:
    t: np.ndarray
    signal: np.ndarray  # CPG1 - CPG2 spikes per step
    freqs: np.ndarray
    psd: np.ndarray
    fc1: float  # suggested from the spectrum
    angles: dict  # variant label -> hip angle per step (deg)
    window: tuple[float, float]  # two periods from the first settled onset, for the figure
    summary: dict  # results/canonical/filter_design.json


def filter_design(net: Network, demo: Mapping, servo_tick_s: float, log: Callable[[str], None]) -> FilterDesign:
    """The demonstration on `net` (table07's half-centre) with config canonical.filter_demo."""
    result = simulate(net, demo["duration_s"])
    raster = result.raster[0].astype(float)
    signal = raster[:, net.index("CPG1")] - raster[:, net.index("CPG2")]
    h = net.h
    t = np.arange(signal.size) * h
    # the period is the simulated oscillator's own (measured from CPG1's burst onsets), not the nominal 1.5 Hz
    onsets = hco_cycles(result.raster[0][:, [net.index("CPG1"), net.index("CPG2")]], h).onsets_s
    period = float(np.median(np.diff(onsets[onsets >= demo["settle_s"]])))
    k0 = int(round(onsets[onsets >= demo["settle_s"]][0] / h))
    whole = k0 + int(round(int((t[-1] - t[k0]) / period) * period / h))
    freqs, psd = power_spectrum(signal[k0:whole], h)
    fc1 = suggest_fc1(signal[k0:whole], h, demo["psd_fraction"], demo["psd_band_max_hz"])
    variants = {"A = B = 0": FilterParams(demo["fc1"], demo["fc2"]),
                f"A = {demo['adaptive']['A']:g}, B = {demo['adaptive']['B']:g}": FilterParams(demo["fc1"], demo["fc2"], **demo["adaptive"])}
    stride = int(round(float(servo_tick_s) / h))  # simulation steps per servo tick
    angles, summary = {}, {"period_s": period, "suggested_fc1_hz": fc1, "integrator": net.integrator,
                           "servo_tick_s": stride * h, "step_s": h, "variants": {}}
    for label, params in variants.items():
        y = lowpass(signal, h, params)
        angle = scale(y, *HIP_RANGE_DEG, reference=y[k0:whole])
        angles[label] = angle
        r_servo, r_step = ripple(angle[k0:whole:stride], stride * h, period), ripple(angle[k0:whole], h, period)
        summary["variants"][label] = {"filter": params.__dict__, "servo_tick": r_servo.__dict__, "every_step": r_step.__dict__}
        log(f"{label}: {r_servo}")
    return FilterDesign(t, signal, freqs, psd, fc1, angles, (t[k0], t[k0] + 2 * period), summary)
