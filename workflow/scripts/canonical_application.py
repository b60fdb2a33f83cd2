"""Rule canonical_application: stage-1 oscillators + stage-2 neurons (p = canonical.phase_deg, 90 deg) in the Canonical network.

For every configured frequency the network is simulated once and its spikes are turned
into angles twice: with the table15 filters and with filters tuned on these spikes
(`cpg.protocols.canonical.application_at`, `cpg.protocols.filter_tuning`: ripple-free, every
joint lagging its command wave like the hip does with table15's hip filter). `canonical.filters`
picks the set written to <f>hz.csv (canonical.output_periods periods at the servo tick, both
legs), the GIFs and recordings; the summary holds both sets' checks, the tuned parameters and
the spike-level diagnostics.
"""

import json
from pathlib import Path

import pandas as pd

from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.pipeline import setup
from cpg.plots.angles import animate_gait, plot_application, plot_filter_comparison
from cpg.protocols.canonical import application_at, filter_at, played_pose, row_at, rows_with_phase, settled_controller
from cpg.protocols.controller_design import Limits, ticks_after
from cpg.protocols.filter_tuning import FilterGrid
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.robot import load_geometry
from cpg.sim.backends import make_instance

smk = snakemake  # noqa: F821
log = setup(smk)
cfg, mode = smk.config["canonical"], smk.config["canonical"]["filters"]
grid = FilterGrid.from_config(cfg["filter_tuning"])
out = Path(smk.output.directory)
out.mkdir(parents=True, exist_ok=True)
geo = load_geometry(cfg["geometry"])
tick = float(smk.config["controller"]["servo_tick_s"])
limits = Limits.from_config(smk.config["controller"])
stage1 = pd.read_csv(smk.input.stage1)
stage2 = rows_with_phase(pd.read_csv(smk.input.stage2), float(cfg["phase_deg"]), smk.input.stage2)
filters = pd.read_csv(smk.input.filters_table)

summary, curves = {}, {"table15": {}, "tuned": {}}
for f, csv_path in zip(cfg["frequencies_hz"], smk.output.csv, strict=True):
    hip15, knee15 = (filter_at(filters, f, j, smk.input.filters_table) for j in ("hip", "knee"))
    runs, summary[f"{f:g}"] = application_at(row_at(stage1, f, "stage 1"), row_at(stage2, f, "stage 2"), f, hip15, knee15,
                                             cfg, grid, tick)
    for label, (top, run, res) in runs.items():
        curves[label][f] = run.servo_samples(res["window_start_s"], cfg["output_periods"] / f, tick)
        by = summary[f"{f:g}"]["by_filters"][label]
        log(f"{f:g} Hz {label}: left {by['checks']['left']}, knee filter {by['filters']['left_knee']}")
    top, run, res = runs[mode]
    ctl = settled_controller(top, run, res["window_start_s"], f, cfg["settle_periods"], limits, tick, top.network.name,
                             {"stage": "canonical", "frequency_hz": f, "filters": mode, "source": cfg["source"]})
    save_controller(ctl, out / f"{f:g}hz.yaml")
    played = make_instance(ctl, "numba").run(ticks_after(cfg["output_periods"] / f, tick), traces=True)
    write_csv(played.table(ctl.joint_names), csv_path)
    curves[mode][f] = (played.time_s, {j: played.commands_deg[:, k] for k, j in enumerate(ctl.joint_names)})
    n = int(round(1 / f / tick))  # one period for the GIF
    animate_gait(played.time_s[:n], played_pose(played, ctl.joint_names, geo, n), out / f"walk_{f:g}hz.gif",
                 f"Canonical, {f:g} Hz ({mode} filters)", cfg["gif_fps"])
    record_controller_run(played, ctl, out / f"{f:g}hz.mcap", out / f"{f:g}hz.rrd",
                          run_metadata(stage="canonical", config=smk.config, extra={"frequency_hz": f, "filters": mode}), geo)
plot_application(curves[mode], smk.output.figure)
plot_filter_comparison(curves, smk.output.comparison_figure)
with open(smk.output.summary, "w") as fh:
    json.dump({"source": cfg["source"], "filters": mode, "frequencies": summary}, fh, indent=2)
