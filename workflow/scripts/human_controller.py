"""Combined two-leg controller, its tables and recording, figures and the report section (rule human_controller).

The measurements are `cpg.protocols.human.results`, the section `cpg.protocols.human.report`.
"""

import json
from pathlib import Path

import pandas as pd

from cpg.gait import read_cycle
from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.pipeline import job_seconds, setup
from cpg.plots import human as plots
from cpg.protocols.controller_design import Limits, measure_startup, ticks_after, warm_start_ticks
from cpg.protocols.human import JOINTS, combined_controller, controller_from_record, hco_from_config, load_initial_genes, make_target
from cpg.protocols.human.records import load_run_records
from cpg.protocols.human.report import section_parts, thesis_shares
from cpg.protocols.human.results import combined_design, joint_result, summary
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.reporting import write_section
from cpg.sim.backends import make_instance

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg, ccfg, out = smk.config["human"], smk.config["controller"], smk.output
thesis = pd.read_csv(smk.input.thesis).set_index("controller")
hco = hco_from_config(cfg)
T = 1.0 / hco.frequency_hz
cycle = read_cycle(smk.input.cycle)
records = load_run_records(smk.input.runs)
histories = {j: pd.read_csv(p).to_dict("records") for j, p in zip(JOINTS, smk.input.histories)}
targets = {j: make_target(cycle, cfg["leg"], j, float(cfg["frequency_hz"]), float(cfg["sample_spacing_s"])) for j in JOINTS}
initial = load_initial_genes(cfg["initial_genes"], cfg["initial_column"])

results = {j: joint_result(hco, records[j], targets[j], initial) for j in JOINTS}
for j, r in results.items():
    log(f"{j}: start MSE {r.mses['start (table16)']:.2f}, thesis protocol {r.mses['thesis protocol']:.3f}, "
        f"final {r.mses['final']:.3f} deg^2")
plots.plot_joint_results(results, targets, thesis_shares(thesis), histories,
                         [float(cfg["threshold_deg2"]), float(cfg["refine"]["threshold_deg2"])], out.figures)

# the combined controller: one controller file, run tick by tick
tick, periods = float(ccfg["servo_tick_s"]), int(cfg["combined"]["periods"])
ctl = combined_controller(hco, [controller_from_record(records[j]) for j in JOINTS], Limits.from_config(ccfg), tick,
                          warm_start_ticks(ccfg, T), provenance={"stage": "human_controller", "seed": int(cfg["seed"])})
save_controller(ctl, out.network)
run = make_instance(ctl, "numba").run(ticks_after(periods * T, tick), traces=True)
table = run.table(ctl.joint_names)
write_csv(table, out.combined)
n_play = int(round(T / tick))  # one period of ticks from the start-up state, for table playback
write_csv({k: v[:n_play] for k, v in table.items()}, out.playback)
plots.plot_combined(run.time_s, {f"{j}_deg": run.commands_deg[:, k] for k, j in enumerate(ctl.joint_names)}, T, out.figures[4])
startup = measure_startup(ctl, run.n_ticks)
log(f"start-up: cold start clamps {startup.cold_clamped}, leaves the range until {startup.cold_settling_s:.2f} s; "
    f"warm start clamps {startup.warm_clamped}")
combined = combined_design(ctl, targets, T, periods)  # from rest, every update: left-leg MSE, right leg's shift
log(f"combined: {ctl.network.n} neurons; left-vs-right-shifted max deviation {combined.legs.deviation_deg} "
    f"(last period {combined.legs.last_period_deviation_deg}); left-leg MSE {combined.left_mse}")
record_controller_run(run, ctl, out.mcap, out.rrd, run_metadata(stage="human_controller", config=smk.config, seed=int(cfg["seed"])))
log("recording written")

with open(out.summary, "w") as fh:
    json.dump(summary(hco, cfg, records, results, combined, ctl.network.n, n_play, startup, ctl.network.h), fh, indent=1)
stats = pd.read_csv(smk.input.statistics[0]) if smk.input.statistics else None
evolve_s = {Path(p).stem: job_seconds(p) for p in smk.input.evolve_job_times}  # joint -> s
if stats is not None:  # seed job times beside the results: <joint>_seed<seed>.tsv
    seed_s = {Path(p).stem: job_seconds(p) for p in smk.input.seed_job_times}
    stats["wall_time_s"] = [seed_s[f"{j}_seed{s}"] for j, s in zip(stats["joint"], stats["seed"])]
write_section(out.section, "human", "Human-like controller (thesis 15.2 and 16.4)", *section_parts(
    cfg=cfg, thesis=thesis, records=records, evolve_seconds=evolve_s, targets=targets, results=results, combined=combined,
    stride_s=cycle.stride_s, frequency_hz=hco.frequency_hz, n_neurons=ctl.network.n, h=ctl.network.h, tick_s=tick,
    periods=periods, playback_samples=n_play, figures=out.figures, stats=stats if stats is not None and len(stats) else None))
log("section written")
