"""Rule half_centre_runs: RK4 check, single-neuron demos, table04 and table07 half-centres.

Writes figures, MCAP + rerun recordings and results/half_centre/runs.json (the measured
numbers the report section compares with the thesis).
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from cpg.protocols.half_centre import (
    hco_cycles, rk4_check, stepped_input_run, table04_networks, table07_network, table11_neurons,
)
from cpg.io.tables import read_table
from cpg.sim.kernel import simulate
from cpg.pipeline import setup
from cpg.plots import half_centre as plots
from cpg.record import Recorder, record_simulation, run_metadata

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["half_centre"]
out = smk.output
rec_dir = Path(out.recordings)
rec_dir.mkdir(parents=True, exist_ok=True)
integrators = cfg["integrators"]
main = integrators[0]
# the thesis' plain-IFA table04 half-centre (Table 6, sections 9.1 and 10.1, Figures 18-20; the reported_behaviour
# column of data/thesis/table04_ifa2_test.csv): it starts just below 0.5 Hz and settles at 0.63 Hz from about 7.6 s
THESIS_IFA_STEADY_HZ = 0.63
THESIS_IFA_START_BELOW_HZ = 0.5
THESIS_IFA_STEADY_FROM_S = 7.6
#: table11 column of the tonic input between t_on and t_off, as printed (Appendix 1)
TABLE11_A_ON = "a_0p5_to_2p5s"


def meta(run, **extra):
    return run_metadata(stage="half_centre", config=smk.config, extra={"run": run, **extra})


summary = {"integrators": integrators,
           "thesis_ifa": {"steady_hz": THESIS_IFA_STEADY_HZ, "start_below_hz": THESIS_IFA_START_BELOW_HZ,
                          "steady_from_s": THESIS_IFA_STEADY_FROM_S}}

check = rk4_check(cfg["rk4"]["t_end_s"], cfg["rk4"]["h"])
plots.plot_rk4(check, out.fig_rk4)
summary["rk4"] = {"x_end": float(check.x[-1]), "exact_end": float(check.exact[-1]),
                  "max_abs_error": check.max_abs_error, "max_rel_error": check.max_rel_error}
log(f"RK4 check: x(1) = {check.x[-1]!r}, e = {check.exact[-1]!r}, max relative error {check.max_rel_error:.3g}")

sn = cfg["single_neuron"]
demos = {}
summary["single_neuron"] = {}
printed_a_on = read_table(sn["table"], ("demo", TABLE11_A_ON), text=("demo",)).set_index("demo")[TABLE11_A_ON].astype(float)
for name, neuron in table11_neurons(sn["table"]).items():
    printed = stepped_input_run(neuron, printed_a_on[name], t_on=sn["t_on_s"], t_off=sn["t_off_s"], duration=sn["duration_s"],
                                integrator=main)
    run = stepped_input_run(neuron, sn["a_on"], t_on=sn["t_on_s"], t_off=sn["t_off_s"], duration=sn["duration_s"], integrator=main)
    demos[f"{name} (a = {sn['a_on']:g})"] = run
    spikes = run.spike_times()
    isi = np.diff(spikes)
    summary["single_neuron"][name] = {
        "a_on": sn["a_on"], "spikes": int(len(spikes)), "printed_a_on": float(printed_a_on[name]),
        "b": float(neuron.b), "vthresh": float(neuron.vthresh),
        "spikes_with_printed_a_on": int(len(printed.spike_times())),
        "first_isi_s": float(isi[0]) if len(isi) else None, "last_isi_s": float(isi[-1]) if len(isi) else None,
        "g_max": float(run.result.g.max()), "v_max": float(run.result.v.max()),
    }
    names = [name]
    with Recorder(rec_dir / f"single_{name}.mcap", rec_dir / f"single_{name}.rrd",
                  metadata=meta(f"single_{name}", a_on=sn["a_on"])) as rec:
        rec.log_spikes(spikes, np.zeros(len(spikes), dtype=int), names)
        rec.log_traces(run.t, run.result.v[0], run.result.g[0], names)
        rec.log_scalars(run.t, "input", {"a": run.a})
    log(f"single neuron {name}: a_on {sn['a_on']:g}: {len(spikes)} spikes, g max {run.result.g.max():.4f} "
        f"(printed a_on {printed_a_on[name]:g}: {len(printed.spike_times())} spikes)")
plots.plot_stepped_runs(demos, out.fig_single)


def cycles_summary(cy, res):
    return {
        "frequency_hz": cy.frequency_hz.tolist(), "onsets_s": cy.onsets_s.tolist(),
        "first_hz": cy.first_hz, "steady_hz": cy.steady_hz, "steady_from_s": cy.steady_from_s,
        "phase_deg": cy.phase_deg.tolist(), "v_min": float(res.v.min()), "g_max": float(res.g.max()),
        "spikes": [int(res.raster[0, :, i].sum()) for i in range(res.raster.shape[2])],
        "period_steps": np.rint(np.diff(cy.onsets_s) / res.h).astype(int).tolist(),
    }


t4 = cfg["table04"]
summary["table04"] = {}
cycles = {}
for integrator in integrators:
    for model, net in table04_networks(t4["table"], integrator).items():
        res = simulate(net, t4["duration_s"], traces=True)
        cy = hco_cycles(res.raster[0], net.h, t4["steady_tolerance"])
        summary["table04"][f"{model}/{integrator}"] = cycles_summary(cy, res)
        cycles[f"{model}, {integrator}"] = cy
        log(f"table04 {model} ({integrator}): cycle frequencies {np.round(cy.frequency_hz, 4).tolist()} Hz, "
            f"steady from {cy.steady_from_s:.3f} s, v min {res.v.min():.3f}")
        if integrator == main:
            fig = out.fig_ifa if model == "IFA" else out.fig_ifa2
            plots.plot_hco(res, net.names, f"table04 half-centre, {model} ({integrator} RK4)", fig)
            record_simulation(res, net, rec_dir / f"table04_{model}.mcap", rec_dir / f"table04_{model}.rrd",
                              stage="half_centre", metadata=meta(f"table04_{model}"))
summary["table04_ginc_variants"] = {}
ifa = table04_networks(t4["table"], main)["IFA"]
for ginc in t4["ginc_variants"]:
    net = replace(ifa, neurons=tuple(replace(n, ginc=float(ginc)) for n in ifa.neurons), name=f"table04_IFA_ginc{ginc:g}")
    res = simulate(net, t4["duration_s"], traces=True)
    cy = hco_cycles(res.raster[0], net.h, t4["steady_tolerance"])
    summary["table04_ginc_variants"][repr(float(ginc))] = cycles_summary(cy, res)
    log(f"table04 IFA with ginc {ginc:g}: cycle frequencies {np.round(cy.frequency_hz, 4).tolist()} Hz, steady from {cy.steady_from_s:.3f} s")
plots.plot_cycle_frequencies(
    {k: v for k, v in cycles.items() if k.endswith(main)},
    {f"IFA steady {THESIS_IFA_STEADY_HZ:g} Hz": THESIS_IFA_STEADY_HZ,
     f"start just below {THESIS_IFA_START_BELOW_HZ:g} Hz": THESIS_IFA_START_BELOW_HZ}, out.fig_frequency,
)

t7 = cfg["table07"]
summary["table07"] = {}
for integrator in integrators:
    net = table07_network(t7["table"], integrator)
    res = simulate(net, t7["duration_s"], traces=True)
    cy = hco_cycles(res.raster[0], net.h, t7["steady_tolerance"])
    steps = np.flatnonzero(res.raster[0, :, 0])
    per_burst = np.diff(np.searchsorted(steps * net.h, cy.onsets_s)).tolist()
    summary["table07"][integrator] = {**cycles_summary(cy, res), "cpg1_spikes_per_burst": per_burst}
    log(f"table07 ({integrator}): cycle frequencies {np.round(cy.frequency_hz, 4).tolist()} Hz, CPG1 spikes per burst {per_burst}")
    if integrator == main:
        plots.plot_spike_trains(res, net.names, t7["figure_s"], f"table07 half-centre (I = {net.connections[0].weight:g}), {integrator} RK4", out.fig_1p5hz)
        record_simulation(res, net, rec_dir / "table07_hco_1p5hz.mcap", rec_dir / "table07_hco_1p5hz.rrd",
                          stage="half_centre", metadata=meta("table07_hco_1p5hz"))

with open(out.summary, "w") as f:
    json.dump(summary, f, indent=2)
log("done")
