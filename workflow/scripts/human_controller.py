"""Combined two-leg controller, its tables and recording, figures and the report section (rule human_controller)."""

import json
from dataclasses import asdict

import numpy as np
import pandas as pd

from cpg.gait import read_cycle
from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.protocols.controller_design import (
    Limits, batch_run, measure_startup, ticks_after, warm_start_ticks,
)
from cpg.protocols.human import (
    GENE_NAMES, ControllerFitness, combined_controller, controller_from_record, hco_from_config,
    load_initial_genes, make_target, right_leg_shift, summer_shares,
)
from cpg.readout.angles import record_controller_run
from cpg.sim.kernel import steps_for
from cpg.pipeline import setup
from cpg.plots import human as plots
from cpg.record import run_metadata
from cpg.reporting import (comparison_table, count_summary, figure, html_table, paragraph, quantile_table, seed_summary,
                           write_section)

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["human"]
out = smk.output
JOINTS = ("hip", "knee")
THESIS = pd.read_csv(smk.input.thesis).set_index("controller")

hco = hco_from_config(cfg)
T = 1.0 / hco.frequency_hz
cycle = read_cycle(smk.input.cycle)
records = {}
for path in smk.input.runs:
    with open(path) as fh:
        rec = json.load(fh)
    records[rec["joint"]] = rec
histories = {j: pd.read_csv(p).to_dict("records") for j, p in zip(JOINTS, smk.input.histories)}
targets = {j: make_target(cycle, cfg["leg"], j, float(cfg["frequency_hz"]), float(cfg["sample_spacing_s"])) for j in JOINTS}
initial = load_initial_genes(cfg["initial_genes"], cfg["initial_column"])

# --- per joint: final network's spikes, shares, trajectories -------------------------------
shares, signs, spike_runs, curves, mses = {}, {}, {}, {}, {}
for j in JOINTS:
    rec, tgt = records[j], targets[j]
    final = controller_from_record(rec)
    fit = ControllerFitness(hco, tgt, final.survivors)
    ev = fit.evaluate(final.genes)
    shares[j] = summer_shares(final.genes, final.survivors, ev.result.raster[0])
    signs[j] = final.summer()
    spike_runs[j] = (ev, final, ["CPG1", "CPG2", *final.survivors])
    start = float(ControllerFitness(hco, tgt)(initial)[0])
    thesis_ctl = controller_from_record(rec, "pruned")
    curves[j] = {
        "start (table16)": ControllerFitness(hco, tgt).evaluate(initial).sampled[0],
        "thesis protocol": ControllerFitness(hco, tgt, thesis_ctl.survivors).evaluate(thesis_ctl.genes).sampled[0],
        "final": ev.sampled[0],
    }
    mses[j] = {"start (table16)": start, "thesis protocol": rec["pruned"]["mse_deg2"], "final": rec[rec["final"]]["mse_deg2"]}
    log(f"{j}: start MSE {start:.2f}, thesis protocol {mses[j]['thesis protocol']:.3f}, final {mses[j]['final']:.3f} deg^2")

thesis_shares = {}
for j in JOINTS:
    row = THESIS.loc[j]
    thesis_shares[j] = {n: (float(s), sg) for n, s, sg in zip(row["surviving_neurons"].split(";"),
                                                            row["summer_share_pct"].split(";"), row["signs"].split(";"))}
plots.plot_survivors(shares, signs, thesis_shares, out.figures[0])
plots.plot_spikes(spike_runs, spike_runs["hip"][0].result.h, out.figures[1])
plots.plot_trajectories(targets, curves, mses, out.figures[2])
plots.plot_convergence(histories, [float(cfg["threshold_deg2"]), float(cfg["refine"]["threshold_deg2"])], out.figures[3])

# --- combined controller: one controller file, run tick by tick --------------------------------
controllers = [controller_from_record(records[j]) for j in JOINTS]
ccfg = smk.config["controller"]
tick = float(ccfg["servo_tick_s"])
ctl = combined_controller(hco, controllers, Limits.from_config(ccfg), tick, warm_start_ticks(ccfg, T),
                          provenance={"stage": "human_controller", "seed": int(cfg["seed"])})
save_controller(ctl, out.network)
net = ctl.network
periods = int(cfg["combined"]["periods"])
run = ctl.make_instance("numba").run(ticks_after(periods * T, tick), traces=True)
write_csv(run.table(ctl.joint_names), out.combined)
n_play = int(round(T / tick))  # one period of ticks from the start-up state, for table playback
write_csv({k: v[:n_play] for k, v in run.table(ctl.joint_names).items()}, out.playback)
columns = [f"{j}_deg" for j in ctl.joint_names]
plots.plot_combined(run.time_s, {c: run.commands_deg[:, k] for k, c in enumerate(columns)}, T, out.figures[4])
startup = measure_startup(ctl, run.n_ticks)
log(f"start-up: cold start clamps {startup.cold_clamped}, leaves the range until {startup.cold_settling_s:.2f} s; "
    f"warm start clamps {startup.warm_clamped}")

# the design run (from rest, every update): the fitness' MSE and the right leg's shift
design = batch_run(ctl, steps_for(periods * T, net.h))
angles = {name: design.angles_deg[name] for name in ctl.joint_names}
legs = right_leg_shift(angles, np.flatnonzero(design.raster[:, net.index("CPG1")]), net.h, T, JOINTS,
                       duration_s=periods * T)
best_shift, osc_steps = legs.shift_steps, legs.oscillator_period_steps
shift_dev, shift_dev_half_t, last_dev = legs.deviation_deg, legs.half_period_deviation_deg, legs.last_period_deviation_deg
combined_mse = {j: float(np.mean((targets[j].angle_deg - angles[f"left_{j}"][np.rint((T + targets[j].t_s) / net.h).astype(int)]) ** 2))
                for j in JOINTS}
log(f"combined: {net.n} neurons; left-vs-right-shifted max deviation {shift_dev} (last period {last_dev}); "
    f"left-leg MSE {combined_mse}")

meta = run_metadata(stage="human_controller", config=smk.config, seed=int(cfg["seed"]))
record_controller_run(run, ctl, out.mcap, out.rrd, meta)
log("recording written")

# --- statistics ------------------------------------------------------------------------------
stats_rows = pd.read_csv(smk.input.statistics[0]).to_dict("records") if smk.input.statistics else []

# --- summary and section -----------------------------------------------------------------------
summary = {
    "frequency_hz": hco.frequency_hz, "leg": cfg["leg"], "seed": int(cfg["seed"]),
    "joints": {j: {"thesis_protocol_mse_deg2": records[j]["pruned"]["mse_deg2"],
                   "thesis_protocol_survivors": records[j]["pruned"]["survivors"],
                   "final_mse_deg2": records[j][records[j]["final"]]["mse_deg2"],
                   "final_survivors": records[j][records[j]["final"]]["survivors"],
                   "summer_shares": shares[j], "start_mse_deg2": mses[j]["start (table16)"],
                   "generations": {s: records[j][s]["generations"] for s in ("evolved", "pruned", "refined") if records[j][s]},
                   "wall_time_s": records[j]["wall_time_s"], "combined_left_mse_deg2": combined_mse[j],
                   "right_vs_left_max_dev_deg": shift_dev[j],
                   "right_vs_left_at_half_T_max_dev_deg": shift_dev_half_t[j],
                   "right_vs_left_last_period_max_dev_deg": last_dev[j]} for j in JOINTS},
    "combined_neurons": net.n, "oscillator_period_steps": osc_steps, "playback_samples": n_play,
    "startup": asdict(startup), "right_leg_shift_s": best_shift * net.h,
}
with open(out.summary, "w") as fh:
    json.dump(summary, fh, indent=1)

def yes(ok):
    return "yes" if ok else "no"

rows = []
for j in JOINTS:
    th, rec = THESIS.loc[j], records[j]
    pr, fin = rec["pruned"], rec[rec["final"]]
    n_thesis = len(th["surviving_neurons"].split(";"))
    rows += [
        {"quantity": f"{j} MSE, thesis protocol", "thesis": th["final_mse_deg2"], "ours": pr["mse_deg2"], "unit": "deg²",
         "match": yes(pr["mse_deg2"] <= th["final_mse_deg2"]), "better": "lower", "note": "at or below the thesis = match"},
        {"quantity": f"{j} MSE, refined (beyond)", "thesis": th["final_mse_deg2"], "ours": fin["mse_deg2"], "unit": "deg²",
         "match": yes(fin["mse_deg2"] < float(cfg["refine"]["threshold_deg2"])), "note": f"goal < {cfg['refine']['threshold_deg2']} deg²"},
        {"quantity": f"{j} neurons kept, thesis protocol", "thesis": n_thesis, "ours": len(pr["survivors"]), "unit": "",
         "match": yes(len(pr["survivors"]) <= n_thesis), "better": "lower", "note": ", ".join(pr["survivors"]) + f" (thesis {th['surviving_neurons'].replace(';', ', ')})"},
        {"quantity": f"{j} neurons kept, refined", "thesis": n_thesis, "ours": len(fin["survivors"]), "unit": "",
         "match": yes(len(fin["survivors"]) <= n_thesis), "note": ", ".join(fin["survivors"])},
        {"quantity": f"{j} generations of the first GA run", "thesis": f"≤ {int(th['max_generations'])}",
         "ours": rec["evolved"]["generations"], "unit": "",
         "match": yes(rec["evolved"]["generations"] <= int(th["max_generations"])),
         "note": f"stop below {th['stop_below_deg2']:g} deg² (ours: below {float(cfg['threshold_deg2']):g} deg² "
                 f"or after {int(cfg['max_generations'])} generations)"},
        {"quantity": f"{j} samples compared per period", "thesis": int(th["samples_per_period"]), "ours": targets[j].n, "unit": "",
         "match": yes(targets[j].n == int(th["samples_per_period"]))},
    ]
prune_rows = [{"joint": j, "round": r["round"], "removed": ", ".join(r["removed"]),
               "MSE before": r["mse_before_deg2"], "MSE removed, not re-optimised": r["mse_removed_deg2"],
               "MSE re-optimised": r["mse_after_deg2"], "generations": r["generations"],
               "kept": yes(r["accepted"])} for j in JOINTS for r in records[j]["prune_rounds"]]
share_rows = [{"joint": j, "neuron": n, "A": signs[j][n], "share %": 100 * shares[j][n],
               "thesis share %": thesis_shares[j].get(n, ("–", ""))[0], "thesis sign": thesis_shares[j].get(n, ("", "–"))[1]}
              for j in JOINTS for n in shares[j]]
gene_rows = [{"gene": g, **{f"{j} final": records[j][records[j]["final"]]["genes"][g] for j in JOINTS}} for g in GENE_NAMES]
parts = [
    paragraph(
        f"Targets: the {cfg['leg']} leg of OpenSim's example subject01 (trial walk1, data/gait/README.md), averaged over "
        f"its complete strides by gait_ingest. Hip = hip flexion relative to the pelvis (GaitLab's HIP FLEXEXT analogue, "
        f"as the thesis used): the RedBot's pelvis cannot tilt, so this is also the robot's hip angle. Knee = 180 - knee "
        f"flexion. One stride ({cycle.stride_s:.3f} s) is time-scaled to the controller's {hco.frequency_hz:g} Hz "
        f"({T:.4f} s) and sampled at n = round(T / {cfg['sample_spacing_s']} s) = {targets['hip'].n} points. "
        f"Fitness = MSE between those samples and the second simulated period of the scaled output (docs/human_controller.md)."),
    comparison_table(rows, caption="Thesis vs this project (thesis protocol = Figure 55 as published; refined = beyond the thesis)"),
    paragraph(
        f"Refinement (beyond the thesis): starting from the pruned network, the GA keeps running ({cfg['refine']['restarts']} "
        f"restarts of at most {cfg['refine']['max_generations']} generations, stop below {cfg['refine']['threshold_deg2']} deg²) "
        f"and, while more neurons survive than the thesis kept (hip {cfg['refine']['max_neurons']['hip']}, knee "
        f"{cfg['refine']['max_neurons']['knee']}), the neuron with the smallest summer share is removed. Wall time of "
        f"evolution: hip {records['hip']['wall_time_s']:.1f} s, knee {records['knee']['wall_time_s']:.1f} s (seed {cfg['seed']})."),
    html_table(prune_rows, caption=f"Pruning rounds (Figure 55): |A_k| < {float(cfg['prune_fraction']):g} max|A| removed, "
                                   f"kept only below {float(cfg['accept_below_deg2']):g} deg²")
    if prune_rows else paragraph(f"No pruning round: no summer weight was below {float(cfg['prune_fraction']):g} max|A|."),
    html_table(share_rows, caption="Surviving neurons: summer weight A, share of |A_k| x spikes (Figures 77-78)"),
    figure(out.figures[0], "Survivors' share of the summer and sign, ours vs the thesis (Figures 77-78)"),
    figure(out.figures[2], "Human target vs starting (table16) vs thesis-protocol vs final trajectories (Figures 79-80)"),
    figure(out.figures[1], "Spike trains of the survivors, weighted sum and filtered output (Figures 81-84)"),
    figure(out.figures[3], "Convergence: best MSE per GA generation over the whole protocol"),
    paragraph(
        f"Combined controller: hip and knee networks share one half-centre ({net.n} neurons); the right leg's copies are "
        f"inhibited by the other half-centre neuron, so they run half a period behind. Left-leg MSE of the combined run "
        f"(scale gains fixed by period 2, as in the fitness): hip {combined_mse['hip']:.3f}, knee {combined_mse['knee']:.3f} deg². "
        f"Both legs use the gains the fitness set (the evolved left leg's second period). The right leg equals the left "
        f"leg {best_shift * net.h:.3f} s later (half the oscillator's own period; T/2 = {T / 2:.3f} s) within hip "
        f"{shift_dev['hip']:.2f}°, knee {shift_dev['knee']:.2f}° from t = T (at exactly T/2: {shift_dev_half_t['hip']:.2f}°, "
        f"{shift_dev_half_t['knee']:.2f}°), and within {last_dev['hip']:.2f}°, {last_dev['knee']:.2f}° over the last period, "
        f"past the start-up transient; the half-centre's period is {osc_steps} steps, so the half-period shift is "
        f"{osc_steps // 2} or {osc_steps - osc_steps // 2} steps (docs/human_controller.md). "
        f"results/human/combined.csv has {tick * 1000:g} ms samples over "
        f"{periods} periods; results/human/playback_table.csv holds one period ({n_play} ticks of {tick * 1000:g} ms) "
        f"for a microcontroller to replay; recordings/combined.mcap and .rrd have spikes, potentials, angles and the stick figure."),
    figure(out.figures[4], f"Combined controller: both legs, {tick * 1000:g} ms samples"),
    html_table(gene_rows, caption="Final genes (table16 layout)", digits=6),
]
if stats_rows:
    df = pd.DataFrame(stats_rows)
    agg = []
    for j in JOINTS:
        d = df[df.joint == j]
        th = float(THESIS.loc[j, "final_mse_deg2"])
        agg.append({"joint": j, "seeds": len(d),
                    "thesis protocol MSE median": d.thesis_protocol_mse_deg2.median(),
                    "min": d.thesis_protocol_mse_deg2.min(), "max": d.thesis_protocol_mse_deg2.max(),
                    f"≤ thesis": f"{(d.thesis_protocol_mse_deg2 <= th).sum()}/{len(d)}",
                    "neurons (thesis protocol)": count_summary(d.thesis_protocol_neurons),
                    "refined MSE median": d.final_mse_deg2.median(), "refined max": d.final_mse_deg2.max(),
                    "refined < goal": f"{(d.final_mse_deg2 < float(cfg['refine']['threshold_deg2'])).sum()}/{len(d)}",
                    "neurons (refined)": count_summary(d.final_neurons)})
    parts += [html_table(agg, caption=f"Statistics mode: seeds {seed_summary(cfg['statistics_seeds'])}"),
              figure("results/human/fig_statistics.png", "MSE and surviving-neuron counts over seeds"),
              html_table(quantile_table(df, ["joint"], ["thesis_protocol_mse_deg2", "final_mse_deg2", "wall_time_s"]),
                         caption="MSE (deg^2) and wall time (s) per joint over the seeds: mean and quantiles")]
write_section(out.section, "human", "Human-like controller (thesis 15.2 and 16.4)", *parts)
log("section written")
