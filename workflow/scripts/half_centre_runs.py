"""Rule half_centre_runs: RK4 check, single-neuron demos, table04 and table07 half-centres.

Writes figures, MCAP + rerun recordings and results/half_centre/runs.json (the measured numbers
the report section compares with the thesis); the runs are cpg.protocols.half_centre_runs.
"""

import json
from pathlib import Path

from cpg.pipeline import setup
from cpg.plots import half_centre as plots
from cpg.protocols.half_centre_runs import (
    record_stepped_run, rk4_run, single_neuron_demos, table04_runs, table07_runs, thesis_ifa,
)
from cpg.record import record_simulation, run_metadata

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg, out = smk.config["half_centre"], smk.output
rec_dir = Path(out.recordings)
rec_dir.mkdir(parents=True, exist_ok=True)
integrators = cfg["integrators"]
main = integrators[0]  # the integrator the figures and recordings show


def meta(run, **extra):
    return run_metadata(stage="half_centre", config=smk.config, extra={"run": run, **extra})


def record(shown, run):
    record_simulation(shown.res, shown.net, rec_dir / f"{run}.mcap", rec_dir / f"{run}.rrd", stage="half_centre", metadata=meta(run))


thesis = thesis_ifa(cfg["table04"]["table"])
summary = {"integrators": integrators, "thesis_ifa": thesis}
summary["rk4"], check = rk4_run(cfg["rk4"], log)
plots.plot_rk4(check, out.fig_rk4)

sn = cfg["single_neuron"]
summary["single_neuron"], demos = single_neuron_demos(sn, main, log)
for name, run in demos.items():
    record_stepped_run(run, name, rec_dir / f"single_{name}.mcap", rec_dir / f"single_{name}.rrd", meta(f"single_{name}", a_on=sn["a_on"]))
plots.plot_stepped_runs({f"{name} (a = {sn['a_on']:g})": run for name, run in demos.items()}, out.fig_single)

summary["table04"], summary["table04_ginc_variants"], hco = table04_runs(cfg["table04"], integrators, log)
for model, figure in (("IFA", out.fig_ifa), ("IFA2", out.fig_ifa2)):
    plots.plot_hco(hco[f"{model}, {main}"].res, hco[f"{model}, {main}"].net.names, f"table04 half-centre, {model} ({main} RK4)", figure)
    record(hco[f"{model}, {main}"], f"table04_{model}")
lines = {f"IFA steady {thesis['steady_hz']:g} Hz": thesis["steady_hz"], f"start just below {thesis['start_below_hz']:g} Hz": thesis["start_below_hz"]}
plots.plot_cycle_frequencies({k: s.cycles for k, s in hco.items() if k.endswith(main)}, lines, out.fig_frequency)

summary["table07"], hco7 = table07_runs(cfg["table07"], integrators, log)
title = f"table07 half-centre (I = {hco7[main].net.connections[0].weight:g}), {main} RK4"
plots.plot_spike_trains(hco7[main].res, hco7[main].net.names, cfg["table07"]["figure_s"], title, out.fig_1p5hz)
record(hco7[main], "table07_hco_1p5hz")

with open(out.summary, "w") as f:
    json.dump(summary, f, indent=2)
log("done")
