"""Rule canonical_filter_design: Figures 30-34 and the ripple with and without A, B."""

import json

import numpy as np

from cpg.model.readout import FilterParams
from cpg.readout.filter import lowpass, power_spectrum, ripple, scale, suggest_fc1
from cpg.protocols.half_centre import hco_cycles, table07_network
from cpg.sim.kernel import simulate
from cpg.pipeline import setup
from cpg.plots.angles import plot_filter_design
from cpg.model.topologies import HIP_RANGE_DEG

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["canonical"]["filter_demo"]
# the half-centre runs with the integrator the half-centre stage shows (half_centre.integrators[0])
net = table07_network(smk.input.table07, smk.config["half_centre"]["integrators"][0])
result = simulate(net, cfg["duration_s"])
raster = result.raster[0].astype(float)
signal = raster[:, net.index("CPG1")] - raster[:, net.index("CPG2")]
h = net.h
t = np.arange(signal.size) * h
# the period is the simulated oscillator's own (measured from CPG1's burst onsets), not the nominal 1.5 Hz
onsets = hco_cycles(result.raster[0][:, [net.index("CPG1"), net.index("CPG2")]], h).onsets_s
period = float(np.median(np.diff(onsets[onsets >= cfg["settle_s"]])))
k0 = int(round(onsets[onsets >= cfg["settle_s"]][0] / h))
whole = k0 + int(round(int((t[-1] - t[k0]) / period) * period / h))
freqs, psd = power_spectrum(signal[k0:whole], h)
fc1 = suggest_fc1(signal[k0:whole], h, cfg["psd_fraction"], cfg["psd_band_max_hz"])
variants = {"A = B = 0": FilterParams(cfg["fc1"], cfg["fc2"]),
            f"A = {cfg['adaptive']['A']:g}, B = {cfg['adaptive']['B']:g}": FilterParams(cfg["fc1"], cfg["fc2"], **cfg["adaptive"])}
stride = int(round(float(smk.config["controller"]["servo_tick_s"]) / h))  # simulation steps per servo tick
angles, summary = {}, {"period_s": period, "suggested_fc1_hz": fc1, "integrator": net.integrator,
                       "servo_tick_s": stride * h, "step_s": h, "variants": {}}
for label, params in variants.items():
    y = lowpass(signal, h, params)
    angle = scale(y, *HIP_RANGE_DEG, reference=y[k0:whole])
    angles[label] = angle
    servo = angle[k0:whole:stride]
    r_servo, r_step = ripple(servo, stride * h, period), ripple(angle[k0:whole], h, period)
    summary["variants"][label] = {"filter": params.__dict__, "servo_tick": r_servo.__dict__, "every_step": r_step.__dict__}
    log(f"{label}: {r_servo}")
plot_filter_design(t, signal, freqs, psd, fc1, angles, (t[k0], t[k0] + 2 * period), smk.output.figure)
with open(smk.output.summary, "w") as fh:
    json.dump(summary, fh, indent=2)
