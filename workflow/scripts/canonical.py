"""Rule canonical: stage-1 oscillators + stage-2 p = 90 deg neurons in the Canonical network.

For every configured frequency (table15 filters): <f>hz.csv (two periods at the 20 ms
tick, both legs), the numeric checks, a figure of all frequencies, a GIF per frequency
and MCAP + .rrd recordings.
"""

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.angles import record_angle_run
from cpg.errors import UserError
from cpg.filter import FilterParams
from cpg.pipeline import setup
from cpg.plots.angles import animate_gait, plot_application
from cpg.record import run_metadata
from cpg.robot import load_geometry, pose
from cpg.topologies import analyse, canonical_application

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["canonical"]
out = Path(smk.output.directory)
out.mkdir(parents=True, exist_ok=True)
geo = load_geometry(cfg["geometry"])
stage1 = pd.read_csv(smk.input.stage1)
stage2 = pd.read_csv(smk.input.stage2)
if "phase_deg" in stage2.columns:
    stage2 = stage2[np.isclose(stage2["phase_deg"], 90.0)]
filters = pd.read_csv(smk.input.filters)


def row(table, f, what):
    match = table[np.isclose(table["frequency_hz"], f)]
    if match.empty:
        raise UserError(f"{what}: no row for {f} Hz")
    return match.iloc[0].to_dict()


def filter_for(f, joint):
    r = filters[np.isclose(filters["frequency_hz"], f) & (filters["joint"] == joint)]
    if r.empty:
        raise UserError(f"{smk.input.filters}: no {joint} filter for {f} Hz")
    r = r.iloc[0]
    return FilterParams(float(r["fc1_hz"]), float(r["fc2_hz"]), float(r["A"]), float(r["B"]))


summary, curves = {}, {}
for f, csv_path in zip(cfg["frequencies_hz"], smk.output.csv, strict=True):
    top = canonical_application(row(stage1, f, "stage 1"), row(stage2, f, "stage 2"), f,
                                filter_for(f, "hip"), filter_for(f, "knee"))
    run, result = analyse(top, f, cfg["settle_periods"], cfg["check_periods"])
    result["checks"] = {leg: asdict(c) for leg, c in result["checks"].items()}
    summary[f"{f:g}"] = result
    log(f"{f:g} Hz: measured {result['frequency_hz']:.3f} Hz, left {result['checks']['left']}")
    t, angles = run.servo_samples(result["window_start_s"], cfg["output_periods"] / f)
    table = pd.DataFrame({"time_s": t, **{f"{j}_deg": angles[j] for j in
                                           ("left_hip", "left_knee", "right_hip", "right_knee")}})
    table.to_csv(csv_path, index=False, float_format="%.6f")
    curves[f] = (t, angles)
    n = int(round(1 / f / 0.02))
    legs = pose(*(angles[j][:n] for j in ("left_hip", "left_knee", "right_hip", "right_knee")), geo)
    animate_gait(t[:n], legs, out / f"walk_{f:g}hz.gif", f"Canonical, {f:g} Hz", cfg["gif_fps"])
    record_angle_run(run, top.network, out / f"{f:g}hz.mcap", out / f"{f:g}hz.rrd",
                     run_metadata(stage="canonical", config=smk.config, extra={"frequency_hz": f}), geo)
plot_application(curves, smk.output.figure)
with open(smk.output.summary, "w") as fh:
    json.dump({"source": cfg["source"], "frequencies": summary}, fh, indent=2)
