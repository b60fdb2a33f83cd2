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
from cpg.model.topologies import THESIS_TABLES_HZ, Topology, read_thesis_tables, thesis_1p5hz
from cpg.protocols.canonical import analyse, application_at, filter_at, played_pose, row_at, rows_with_phase, settled_controller
from cpg.protocols.controller_design import Limits, ticks_after
from cpg.protocols.filter_tuning import FilterGrid
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.robot import Geometry, Pose, load_geometry
from cpg.sim.backends import make_instance

Log = Callable[[str], None]
#: the frequency the thesis' tables 08 and 09 give their walking networks (chapter 13, Figures 36, 38, 41)
THESIS_NETWORKS_HZ = THESIS_TABLES_HZ


@dataclass(frozen=True)
class CanonicalSettings:
    """The Canonical run rules' settings, typed and read once at the script boundary from the validated config
    (its `canonical` section and the controller's servo tick and joint limits). Numbers keep the config's types
    (2 periods stays an int), so every output is what the dict gave."""

    frequencies_hz: tuple[float, ...]
    settle_periods: int | float
    check_periods: int | float
    output_periods: int | float
    filters: str  # the set written: "table15" or "tuned"
    source: str  # "pipeline" or "thesis"
    phase_deg: float
    gif_fps: int
    network_filter: FilterParams
    grid: FilterGrid
    geometry: Geometry
    table08: str
    table09: str
    tick_s: float
    limits: Limits

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> "CanonicalSettings":
        can, ctl = config["canonical"], config["controller"]
        return cls(tuple(can["frequencies_hz"]), can["settle_periods"], can["check_periods"], can["output_periods"],
                   can["filters"], can["source"], float(can["phase_deg"]), can["gif_fps"], FilterParams(**can["network_filter"]),
                   FilterGrid.from_config(can["filter_tuning"]), load_geometry(can["geometry"]), can["table08"], can["table09"],
                   float(ctl["servo_tick_s"]), Limits.from_config(ctl))

    @property
    def analysis(self) -> dict[str, int | float]:
        """The periods `application_at` reads (settled, then checked)."""
        return {"settle_periods": self.settle_periods, "check_periods": self.check_periods}


@dataclass(frozen=True)
class NetworkRun:
    """One 1.5 Hz network: its topology, analysed run, networks_1p5hz.json entry, its written controller's run of
    one period and that run's pose (the GIF's)."""

    top: Topology
    run: Any
    result: dict
    played: Any
    pose: Pose


def thesis_networks(settings: CanonicalSettings, config: Mapping, out: Path, log: Log) -> tuple[dict[str, NetworkRun], dict[float, str]]:
    """The thesis' 1.5 Hz networks (tables 08, 09): each analysed, its controller written to out/<name>.yaml and its
    run of one period recorded (out/<name>.mcap, .rrd; `config` is the run metadata's). Returns the runs by name and
    the wiring diagrams' labels of the printed tonic inputs."""
    s = settings
    out.mkdir(parents=True, exist_ok=True)
    t8, t9 = read_thesis_tables(s.table08, s.table09)
    labels = {t8["oscillators"]["I_oscillator"]: "I", t8["motor"]["I270"]: "I270",
              t9["motor"]["I180plus"]: "I180+", t9["motor"]["I90"]: "I90"}
    runs = {}
    for name, top in thesis_1p5hz(t8, t9, s.network_filter).items():
        run, result = analyse(top, THESIS_NETWORKS_HZ, s.settle_periods, s.check_periods)
        result["checks"] = {leg: asdict(c) for leg, c in result["checks"].items()}
        result["coupling"] = coupling_ranges(top.network)
        log(f"{name}: f = {result['frequency_hz']:.3f} Hz, left {result['checks']['left']}")
        ctl = settled_controller(top, run, result["window_start_s"], THESIS_NETWORKS_HZ, s.settle_periods, s.limits, s.tick_s, name,
                                 {"stage": "canonical", "network": name, "frequency_hz": THESIS_NETWORKS_HZ})
        save_controller(ctl, out / f"{name}.yaml")
        played = make_instance(ctl, "numba").run(ticks_after(1 / result["frequency_hz"], s.tick_s), traces=True)
        record_controller_run(played, ctl, out / f"{name}.mcap", out / f"{name}.rrd",
                              run_metadata(stage="canonical", config=config, extra={"network": name}), s.geometry)
        runs[name] = NetworkRun(top, run, result, played, played_pose(played, ctl.joint_names, s.geometry))
    return runs, labels


@dataclass(frozen=True)
class Application:
    """The Canonical application over the configured frequencies: application.json, the servo-tick curves by filter
    set ("table15", "tuned") and frequency, and per frequency the GIF's one period (times, pose) of the written
    controller's run."""

    summary: dict
    curves: dict[str, dict[float, Any]]
    gifs: dict[float, tuple[np.ndarray, Pose]]


def canonical_application(settings: CanonicalSettings, config: Mapping, stage1: str, stage2: str, filters_table: str,
                          csvs: Sequence[str], out: Path, log: Log) -> Application:
    """For every frequency (one CSV of `csvs` each): the network simulated once, its spikes read with table15's
    filters and with tuned ones (`application_at`); the `settings.filters` set's controller written (out/<f>hz.yaml),
    run for `settings.output_periods` periods into the CSV and recorded (out/<f>hz.mcap, .rrd; `config` is the run
    metadata's)."""
    s, mode = settings, settings.filters
    out.mkdir(parents=True, exist_ok=True)
    tick = s.tick_s
    stage1_rows = pd.read_csv(stage1)
    stage2_rows = rows_with_phase(pd.read_csv(stage2), s.phase_deg, stage2)
    filters = pd.read_csv(filters_table)

    summary, curves, gifs = {}, {"table15": {}, "tuned": {}}, {}
    for f, csv_path in zip(s.frequencies_hz, csvs, strict=True):
        hip15, knee15 = (filter_at(filters, f, j, filters_table) for j in ("hip", "knee"))
        runs, summary[f"{f:g}"] = application_at(row_at(stage1_rows, f, "stage 1"), row_at(stage2_rows, f, "stage 2"), f, hip15, knee15,
                                                 s.analysis, s.grid, tick)
        for label, (top, run, res) in runs.items():
            curves[label][f] = run.servo_samples(res["window_start_s"], s.output_periods / f, tick)
            by = summary[f"{f:g}"]["by_filters"][label]
            log(f"{f:g} Hz {label}: left {by['checks']['left']}, knee filter {by['filters']['left_knee']}")
        top, run, res = runs[mode]
        ctl = settled_controller(top, run, res["window_start_s"], f, s.settle_periods, s.limits, tick, top.network.name,
                                 {"stage": "canonical", "frequency_hz": f, "filters": mode, "source": s.source})
        save_controller(ctl, out / f"{f:g}hz.yaml")
        played = make_instance(ctl, "numba").run(ticks_after(s.output_periods / f, tick), traces=True)
        write_csv(played.table(ctl.joint_names), csv_path)
        curves[mode][f] = (played.time_s, {j: played.commands_deg[:, k] for k, j in enumerate(ctl.joint_names)})
        n = int(round(1 / f / tick))  # one period for the GIF
        gifs[f] = (played.time_s[:n], played_pose(played, ctl.joint_names, s.geometry, n))
        record_controller_run(played, ctl, out / f"{f:g}hz.mcap", out / f"{f:g}hz.rrd",
                              run_metadata(stage="canonical", config=config, extra={"frequency_hz": f, "filters": mode}), s.geometry)
    return Application({"source": s.source, "filters": mode, "frequencies": summary}, curves, gifs)
