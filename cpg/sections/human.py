"""The human-like controller's section rule (rule human_controller, thesis 15.2 and 16.4): each joint's result
against the thesis, the combined two-leg controller (its file, tables and recording), figures, summary.json and the
report section. The controller and its run are `cpg.protocols.human.combined_run`, the measurements
`cpg.protocols.human.results`, the rows and text `cpg.protocols.human.report`."""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

import pandas as pd

from cpg.gait import read_cycle
from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.plots import human as plots
from cpg.protocols.human import JOINTS, hco_from_config, load_initial_genes, make_target
from cpg.protocols.human.combined_run import combined_run, job_times
from cpg.protocols.human.records import load_run_records
from cpg.protocols.human.report import section_parts, thesis_shares
from cpg.protocols.human.results import joint_result, summary
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.reporting import write_section


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write the rule's outputs `out` (network, combined, playback, mcap, rrd, figures, summary, section) from its
    inputs `inp` (thesis, cycle, runs, histories, evolve/seed job times, statistics) and the pipeline config."""
    cfg, ccfg = config["human"], config["controller"]
    thesis = pd.read_csv(inp["thesis"]).set_index("controller")
    hco, cycle, records = hco_from_config(cfg), read_cycle(inp["cycle"]), load_run_records(inp["runs"])
    histories = {j: pd.read_csv(p).to_dict("records") for j, p in zip(JOINTS, inp["histories"])}
    targets = {j: make_target(cycle, cfg["leg"], j, float(cfg["frequency_hz"]), float(cfg["sample_spacing_s"])) for j in JOINTS}
    initial = load_initial_genes(cfg["initial_genes"], cfg["initial_column"])

    results = {j: joint_result(hco, records[j], targets[j], initial) for j in JOINTS}
    for j, r in results.items():
        log(f"{j}: start MSE {r.mses['start (table16)']:.2f}, thesis protocol {r.mses['thesis protocol']:.3f}, final {r.mses['final']:.3f} deg^2")
    plots.plot_joint_results(results, targets, thesis_shares(thesis), histories,
                             [float(cfg["threshold_deg2"]), float(cfg["refine"]["threshold_deg2"])], out["figures"])

    c = combined_run(hco, records, targets, cfg, ccfg, log)  # the combined controller: one controller file, run tick by tick
    save_controller(c.ctl, out["network"])
    write_csv(c.table, out["combined"])
    write_csv(c.playback, out["playback"])
    commands = {f"{j}_deg": c.run.commands_deg[:, k] for k, j in enumerate(c.ctl.joint_names)}
    plots.plot_combined(c.run.time_s, commands, 1.0 / hco.frequency_hz, out["figures"][4])
    record_controller_run(c.run, c.ctl, out["mcap"], out["rrd"], run_metadata(stage="human_controller", config=config, seed=int(cfg["seed"])))
    log("recording written")

    with open(out["summary"], "w") as fh:
        json.dump(summary(hco, cfg, records, results, c.combined, c.ctl.network.n, c.n_play, c.startup, c.ctl.network.h), fh, indent=1)
    evolve_s, stats = job_times(inp["evolve_job_times"], inp["seed_job_times"],
                                pd.read_csv(inp["statistics"][0]) if inp["statistics"] else None)
    write_section(out["section"], "human", "Human-like controller (thesis 15.2 and 16.4)", *section_parts(
        cfg=cfg, thesis=thesis, records=records, evolve_seconds=evolve_s, targets=targets, results=results, combined=c.combined,
        stride_s=cycle.stride_s, frequency_hz=hco.frequency_hz, n_neurons=c.ctl.network.n, h=c.ctl.network.h, tick_s=c.tick_s,
        periods=c.periods, playback_samples=c.n_play, figures=out["figures"], stats=stats if stats is not None and len(stats) else None))
    log("section written")
