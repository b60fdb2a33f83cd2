"""Rule canonical_filter_design: Figures 30-34 and the ripple with and without A, B."""

import json

import numpy as np

from cpg.filter import FilterParams, lowpass, power_spectrum, ripple, scale, suggest_fc1
from cpg.half_centre import table07_network
from cpg.neuron import simulate
from cpg.pipeline import setup
from cpg.plots.angles import plot_filter_design
from cpg.topologies import HIP_RANGE_DEG, burst_onsets

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["canonical"]["filter_demo"]
net = table07_network(smk.input.table07)
result = simulate(net, cfg["duration_s"])
raster = result.raster[0].astype(float)
signal = raster[:, net.index("CPG1")] - raster[:, net.index("CPG2")]
h = net.h
t = np.arange(signal.size) * h
onsets = burst_onsets(t[raster[:, 0] > 0], 1 / 1.5)
period = float(np.median(np.diff(onsets[onsets >= cfg["settle_s"]])))
k0 = int(round(onsets[onsets >= cfg["settle_s"]][0] / h))
whole = k0 + int(round(int((t[-1] - t[k0]) / period) * period / h))
freqs, psd = power_spectrum(signal[k0:whole], h)
fc1 = suggest_fc1(signal[k0:whole], h, cfg["psd_fraction"], cfg["psd_band_max_hz"])
variants = {"A = B = 0": FilterParams(cfg["fc1"], cfg["fc2"]),
            f"A = {cfg['adaptive']['A']:g}, B = {cfg['adaptive']['B']:g}": FilterParams(cfg["fc1"], cfg["fc2"], **cfg["adaptive"])}
angles, summary = {}, {"period_s": period, "suggested_fc1_hz": fc1, "variants": {}}
for label, params in variants.items():
    y = lowpass(signal, h, params)
    angle = scale(y, *HIP_RANGE_DEG, reference=y[k0:whole])
    angles[label] = angle
    servo = angle[k0:whole:10]
    r20, r2 = ripple(servo, 0.02, period), ripple(angle[k0:whole], h, period)
    summary["variants"][label] = {"filter": params.__dict__, "servo_20ms": r20.__dict__, "step_2ms": r2.__dict__}
    log(f"{label}: {r20}")
plot_filter_design(t, signal, freqs, psd, fc1, angles, (t[k0], t[k0] + 2 * period), smk.output.figure)
with open(smk.output.summary, "w") as fh:
    json.dump(summary, fh, indent=2)
