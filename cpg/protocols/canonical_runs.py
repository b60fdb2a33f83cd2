"""The Canonical stage's two run rules (thesis 13, 16.3), everything but their figures: the thesis' 1.5 Hz networks
(rule canonical_networks, tables 08/09, Figures 36, 38, 41) and the Canonical application per frequency (rule
canonical_application). Each analyses its runs (`cpg.protocols.canonical`), writes the controller files, the CSVs
and the MCAP + .rrd recordings, and returns what the workflow script draws (figures and GIFs sit above this layer).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from cpg.analysis.coupling import coupling_ranges
from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.model.readout import FilterParams
from cpg.model.topologies import Topology, read_thesis_tables, thesis_1p5hz
from cpg.protocols.canonical import analyse, application_at, filter_at, played_pose, row_at, rows_with_phase, settled_controller
from cpg.protocols.controller_design import Limits, ticks_after
from cpg.protocols.filter_tuning import FilterGrid
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.robot import Pose, load_geometry
from cpg.sim.backends import make_instance

Log = Callable[[str], None]


@dataclass(frozen=True)
class NetworkRun:
    """One 1.5 Hz network: its topology, analysed run, networks_1p5hz.json entry, its written controller's run of
    one period and that run's pose (the GIF's)."""

    top: Topology
    run: Any
    result: dict
    played: Any
    pose: Pose


def thesis_networks(config: Mapping, out: Path, log: Log) -> tuple[dict[str, NetworkRun], dict[float, str]]:
    """The thesis' 1.5 Hz networks (tables 08, 09): each analysed, its controller written to out/<name>.yaml and its
    run of one period recorded (out/<name>.mcap, .rrd). Returns the runs by name and the wiring diagrams' labels of
    the printed tonic inputs."""
    cfg = config["canonical"]
    out.mkdir(parents=True, exist_ok=True)
    geo = load_geometry(cfg["geometry"])
    tick = float(config["controller"]["servo_tick_s"])
    limits = Limits.from_config(config["controller"])
    t8, t9 = read_thesis_tables(cfg["table08"], cfg["table09"])
    labels = {t8["oscillators"]["I_oscillator"]: "I", t8["motor"]["I270"]: "I270",
              t9["motor"]["I180plus"]: "I180+", t9["motor"]["I90"]: "I90"}
    runs = {}
    for name, top in thesis_1p5hz(t8, t9, FilterParams(**cfg["network_filter"])).items():
        run, result = analyse(top, 1.5, cfg["settle_periods"], cfg["check_periods"])
        result["checks"] = {leg: asdict(c) for leg, c in result["checks"].items()}
        result["coupling"] = coupling_ranges(top.network)
        log(f"{name}: f = {result['frequency_hz']:.3f} Hz, left {result['checks']['left']}")
        ctl = settled_controller(top, run, result["window_start_s"], 1.5, cfg["settle_periods"], limits, tick, name,
                                 {"stage": "canonical", "network": name, "frequency_hz": 1.5})
        save_controller(ctl, out / f"{name}.yaml")
        played = make_instance(ctl, "numba").run(ticks_after(1 / result["frequency_hz"], tick), traces=True)
        record_controller_run(played, ctl, out / f"{name}.mcap", out / f"{name}.rrd",
                              run_metadata(stage="canonical", config=config, extra={"network": name}), geo)
        runs[name] = NetworkRun(top, run, result, played, played_pose(played, ctl.joint_names, geo))
    return runs, labels




@dataclass(frozen=True)
class Application:
    """The Canonical application over the configured frequencies: application.json, the servo-tick curves by filter
    set ("table15", "tuned") and frequency, and per frequency the GIF's one period (times, pose) of the written
    controller's run."""

    summary: dict
    curves: dict[str, dict[float, Any]]
    gifs: dict[float, tuple[np.ndarray, Pose]]


def canonical_application(config: Mapping, stage1: str, stage2: str, filters_table: str, csvs: Sequence[str], out: Path,
                          log: Log) -> Application:
    """For every `canonical.frequencies_hz` (one CSV of `csvs` each): the network simulated once, its spikes read with
    table15's filters and with tuned ones (`application_at`); the `canonical.filters` set's controller written
    (out/<f>hz.yaml), run for `canonical.output_periods` periods into the CSV and recorded (out/<f>hz.mcap, .rrd)."""
    cfg, mode = config["canonical"], config["canonical"]["filters"]
    grid = FilterGrid.from_config(cfg["filter_tuning"])
    out.mkdir(parents=True, exist_ok=True)
    geo = load_geometry(cfg["geometry"])
    tick = float(config["controller"]["servo_tick_s"])
    limits = Limits.from_config(config["controller"])
    stage1_rows = pd.read_csv(stage1)
    stage2_rows = rows_with_phase(pd.read_csv(stage2), float(cfg["phase_deg"]), stage2)
    filters = pd.read_csv(filters_table)

    summary, curves, gifs = {}, {"table15": {}, "tuned": {}}, {}
    for f, csv_path in zip(cfg["frequencies_hz"], csvs, strict=True):
        hip15, knee15 = (filter_at(filters, f, j, filters_table) for j in ("hip", "knee"))
        runs, summary[f"{f:g}"] = application_at(row_at(stage1_rows, f, "stage 1"), row_at(stage2_rows, f, "stage 2"), f, hip15, knee15,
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
        gifs[f] = (played.time_s[:n], played_pose(played, ctl.joint_names, geo, n))
        record_controller_run(played, ctl, out / f"{f:g}hz.mcap", out / f"{f:g}hz.rrd",
                              run_metadata(stage="canonical", config=config, extra={"frequency_hz": f, "filters": mode}), geo)
    return Application({"source": cfg["source"], "filters": mode, "frequencies": summary}, curves, gifs)
