"""Rule canonical_application: stage-1 oscillators + stage-2 neurons (p = canonical.phase_deg, 90 deg) in the Canonical network.

For every configured frequency the network is simulated once and its spikes are turned
into angles twice: with the table15 filters and with filters tuned on these spikes
(`cpg.protocols.filter_tuning`: ripple-free, every joint lagging its command wave like the hip
does with table15's hip filter). `canonical.filters` picks the set written to <f>hz.csv
(canonical.output_periods periods at the servo tick, both legs), the GIFs and recordings; the summary holds
both sets' checks, the tuned parameters and the spike-level diagnostics.
"""

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.protocols.controller_design import Limits, design_controller, ticks_after
from cpg.analysis.bursts import burst_shape
from cpg.analysis.gait import fundamental_phase_deg
from cpg.readout.angles import record_controller_run
from cpg.errors import UserError
from cpg.readout.filter import FilterParams
from cpg.protocols.filter_tuning import FilterGrid, Window, design_filters
from cpg.pipeline import setup
from cpg.plots.angles import animate_gait, plot_application, plot_filter_comparison
from cpg.record import run_metadata
from cpg.robot import load_geometry, pose
from cpg.protocols.canonical import analyse, canonical_application

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["canonical"]
mode = cfg["filters"]
grid = FilterGrid.from_config(cfg["filter_tuning"])
out = Path(smk.output.directory)
out.mkdir(parents=True, exist_ok=True)
geo = load_geometry(cfg["geometry"])
tick = float(smk.config["controller"]["servo_tick_s"])
limits = Limits.from_config(smk.config["controller"])
stage1 = pd.read_csv(smk.input.stage1)
stage2 = pd.read_csv(smk.input.stage2)
# the knee neurons: the stage-2 neurons of this phase behind CPG1 (the Canonical network's knee delay)
phase_deg = float(cfg["phase_deg"])
if "phase_deg" in stage2.columns:
    stage2 = stage2[np.isclose(stage2["phase_deg"], phase_deg)]
    if stage2.empty:
        raise UserError(f"{smk.input.stage2}: no row with phase_deg {phase_deg:g} (config canonical.phase_deg)")
filters = pd.read_csv(smk.input.filters_table)
#: every joint is tuned to the lag its leg's hip has with table15's hip filter
REFERENCE_OF = {"left_hip": "left_hip", "left_knee": "left_hip", "right_hip": "right_hip", "right_knee": "right_hip"}
JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")


def row(table, f, what):
    match = table[np.isclose(table["frequency_hz"], f)]
    if match.empty:
        raise UserError(f"{what}: no row for {f} Hz")
    return match.iloc[0].to_dict()


def filter_for(f, joint):
    r = filters[np.isclose(filters["frequency_hz"], f) & (filters["joint"] == joint)]
    if r.empty:
        raise UserError(f"{smk.input.filters_table}: no {joint} filter for {f} Hz")
    r = r.iloc[0]
    return FilterParams(float(r["fc1_hz"]), float(r["fc2_hz"]), float(r["A"]), float(r["B"]))


def diagnostics(top, run, result, h):
    """Spike-level reasons for the angle-level knee lag (left leg)."""
    period = 1.0 / result["frequency_hz"]
    k0, k1 = result["window_steps"]
    t = run.t[k0:k1] - run.t[k0]
    steps, neurons = run.result.spikes()
    shape = {n: burst_shape(steps[neurons == top.network.index(n)] * h, period) for n in ("LHF", "LKE")}

    def lag(knee, hip):
        return (fundamental_phase_deg(knee[k0:k1], t, 1 / period) - fundamental_phase_deg(hip[k0:k1], t, 1 / period)) % 360

    return {"knee_onset_lag_deg": result["phases"]["LKE"]["measured_deg"],
            "hip_burst": shape["LHF"], "knee_burst": shape["LKE"],
            "summed_signal_knee_lag_deg": float(lag(run.signals["left_knee"], run.signals["left_hip"]))}


summary = {}
curves = {"table15": {}, "tuned": {}}
for f, csv_path in zip(cfg["frequencies_hz"], smk.output.csv, strict=True):
    hip15, knee15 = filter_for(f, "hip"), filter_for(f, "knee")
    top15 = canonical_application(row(stage1, f, "stage 1"), row(stage2, f, "stage 2"), f, hip15, knee15)
    run15, res15 = analyse(top15, f, cfg["settle_periods"], cfg["check_periods"])
    h = top15.network.h
    k0, k1 = res15["window_steps"]
    window = Window(int(round(cfg["settle_periods"] / f / h)), k0, k1, h, res15["frequency_hz"],
                    int(round(tick / h)))
    design = design_filters(run15, top15.network.names, top15.joints.joints, REFERENCE_OF,
                            {"left_hip": hip15, "right_hip": hip15}, grid, window)
    top_tuned = top15.with_joint_filters({j: d["tuned"].params for j, d in design.items()})
    run_tuned, res_tuned = analyse(top_tuned, f, cfg["settle_periods"], cfg["check_periods"], result=run15.result)
    runs = {"table15": (top15, run15, res15), "tuned": (top_tuned, run_tuned, res_tuned)}
    by_filters = {}
    for label, (top, run, res) in runs.items():
        ripple_of = {j: design[j]["current" if label == "table15" else "tuned"] for j in JOINTS}
        by_filters[label] = {**res, "checks": {leg: asdict(c) for leg, c in res["checks"].items()},
                             "filters": {j: ripple_of[j].to_dict() for j in JOINTS}}
        curves[label][f] = run.servo_samples(res["window_start_s"], cfg["output_periods"] / f, tick)
    summary[f"{f:g}"] = {"by_filters": by_filters, "diagnostics": diagnostics(top15, run15, res15, h),
                         "target_lag_deg": {j: d["target_lag_deg"] for j, d in design.items()}}
    for label in runs:
        log(f"{f:g} Hz {label}: left {by_filters[label]['checks']['left']}, "
            f"knee filter {by_filters[label]['filters']['left_knee']}")
    top, run, res = runs[mode]
    # the written controller: these filters, scaled on the settled run, starting at the measured window
    k_settle = int(round(cfg["settle_periods"] / f / h))
    ctl = design_controller(top.network, top.joints, limits, (k_settle, run.t.size), ticks_after(res["window_start_s"], tick),
                            servo_tick_s=tick, name=top.network.name,
                            provenance={"stage": "canonical", "frequency_hz": f, "filters": mode, "source": cfg["source"]})
    save_controller(ctl, out / f"{f:g}hz.yaml")
    played = ctl.make_instance("numba").run(ticks_after(cfg["output_periods"] / f, tick), traces=True)
    write_csv(played.table(ctl.joint_names), csv_path)
    curves[mode][f] = (played.time_s, {j: played.commands_deg[:, k] for k, j in enumerate(ctl.joint_names)})
    n = int(round(1 / f / tick))
    legs = pose(*(played.commands_deg[:n, ctl.joint_names.index(j)] for j in JOINTS), geo)
    animate_gait(played.time_s[:n], legs, out / f"walk_{f:g}hz.gif", f"Canonical, {f:g} Hz ({mode} filters)", cfg["gif_fps"])
    record_controller_run(played, ctl, out / f"{f:g}hz.mcap", out / f"{f:g}hz.rrd",
                          run_metadata(stage="canonical", config=smk.config, extra={"frequency_hz": f, "filters": mode}), geo)
plot_application(curves[mode], smk.output.figure)
plot_filter_comparison(curves, smk.output.comparison_figure)
with open(smk.output.summary, "w") as fh:
    json.dump({"source": cfg["source"], "filters": mode, "frequencies": summary}, fh, indent=2)
