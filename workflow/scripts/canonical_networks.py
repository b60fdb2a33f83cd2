"""Rule canonical_networks: the thesis' 1.5 Hz networks (tables 08, 09), Figures 36, 38, 41.

Per network: the numeric checks, a figure, a generated wiring diagram, a GIF of one
period, the network file (with its joint mapping in meta) and MCAP + .rrd recordings.
"""

import json
from dataclasses import asdict
from pathlib import Path

from cpg.analysis.coupling import coupling_ranges
from cpg.model.controller import save_controller
from cpg.model.readout import FilterParams
from cpg.model.topologies import read_thesis_tables, thesis_1p5hz
from cpg.pipeline import setup
from cpg.plots.angles import animate_gait, plot_network_angles, plot_wiring
from cpg.protocols.canonical import analyse, played_pose, settled_controller
from cpg.protocols.controller_design import Limits, ticks_after
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.robot import load_geometry
from cpg.sim.backends import make_instance

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["canonical"]
out = Path(smk.output.directory)
out.mkdir(parents=True, exist_ok=True)
geo = load_geometry(cfg["geometry"])
tick = float(smk.config["controller"]["servo_tick_s"])
limits = Limits.from_config(smk.config["controller"])
t8, t9 = read_thesis_tables(cfg["table08"], cfg["table09"])
labels = {t8["oscillators"]["I_oscillator"]: "I", t8["motor"]["I270"]: "I270",
          t9["motor"]["I180plus"]: "I180+", t9["motor"]["I90"]: "I90"}
summary = {}
for name, top in thesis_1p5hz(t8, t9, FilterParams(**cfg["network_filter"])).items():
    run, result = analyse(top, 1.5, cfg["settle_periods"], cfg["check_periods"])
    result["checks"] = {leg: asdict(c) for leg, c in result["checks"].items()}
    result["coupling"] = coupling_ranges(top.network)
    summary[name] = result
    log(f"{name}: f = {result['frequency_hz']:.3f} Hz, left {result['checks']['left']}")
    start = result["window_start_s"]
    plot_network_angles(run, top.network.names, (start, start + 2 / result["frequency_hz"]),
                        f"{name} at 1.5 Hz (table0{8 if '2' not in name else 9})", out / f"fig_{name}.png")
    plot_wiring(top, out / f"wiring_{name}.png", labels)
    ctl = settled_controller(top, run, start, 1.5, cfg["settle_periods"], limits, tick, name,
                             {"stage": "canonical", "network": name, "frequency_hz": 1.5})
    save_controller(ctl, out / f"{name}.yaml")
    played = make_instance(ctl, "numba").run(ticks_after(1 / result["frequency_hz"], tick), traces=True)
    animate_gait(played.time_s, played_pose(played, ctl.joint_names, geo), out / f"walk_{name}.gif", name, cfg["gif_fps"])
    record_controller_run(played, ctl, out / f"{name}.mcap", out / f"{name}.rrd",
                          run_metadata(stage="canonical", config=smk.config, extra={"network": name}), geo)
with open(smk.output.summary, "w") as fh:
    json.dump(summary, fh, indent=2)
