"""Rule half_centre_runs: RK4 check, single-neuron demos, table04 and table07 half-centres.

Writes figures, MCAP + rerun recordings and results/half_centre/runs.json (the measured numbers
the report section compares with the thesis); the runs and recordings are cpg.protocols.half_centre_runs.
"""

import json
from pathlib import Path

from cpg.pipeline import setup
from cpg.plots import half_centre as plots
from cpg.protocols.half_centre_runs import run_stage

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg, out = smk.config["half_centre"], smk.output
main = cfg["integrators"][0]  # the integrator the figures and recordings show
runs = run_stage(smk.config, Path(out.recordings), log)
thesis, hco, hco7 = runs.summary["thesis_ifa"], runs.table04, runs.table07

plots.plot_rk4(runs.rk4, out.fig_rk4)
plots.plot_stepped_runs({f"{name} (a = {cfg['single_neuron']['a_on']:g})": run for name, run in runs.single_neuron.items()}, out.fig_single)
for model, figure in (("IFA", out.fig_ifa), ("IFA2", out.fig_ifa2)):
    plots.plot_hco(hco[f"{model}, {main}"].res, hco[f"{model}, {main}"].net.names, f"table04 half-centre, {model} ({main} RK4)", figure)
lines = {f"IFA steady {thesis['steady_hz']:g} Hz": thesis["steady_hz"], f"start just below {thesis['start_below_hz']:g} Hz": thesis["start_below_hz"]}
plots.plot_cycle_frequencies({k: s.cycles for k, s in hco.items() if k.endswith(main)}, lines, out.fig_frequency)
title = f"table07 half-centre (I = {hco7[main].net.connections[0].weight:g}), {main} RK4"
plots.plot_spike_trains(hco7[main].res, hco7[main].net.names, cfg["table07"]["figure_s"], title, out.fig_1p5hz)

with open(out.summary, "w") as f:
    json.dump(runs.summary, f, indent=2)
log("done")
