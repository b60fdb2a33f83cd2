"""The human-like controller's section rule (rule human_controller, thesis 15.2 and 16.4): each joint's result
against the thesis, the combined two-leg controller (its file, tables and recording), figures, summary.json and the
report section (the thesis-vs-ours rows, pruning, shares, genes, statistics, prose). The controller and its run are
`cpg.protocols.human.combined_run`, the measurements `cpg.protocols.human.results`.
"""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping, Sequence

import pandas as pd

from cpg.gait import read_cycle
from cpg.io.csv import write_csv
from cpg.model.controller import save_controller
from cpg.plots import human as plots
from cpg.protocols.human import JOINTS
from cpg.protocols.human.combined_run import combined_run, job_times
from cpg.protocols.human.network import GENE_NAMES
from cpg.protocols.human.records import load_run_records
from cpg.protocols.human.results import CombinedDesign, JointResult, joint_result, summary
from cpg.protocols.human.settings import HumanSettings
from cpg.protocols.human.targets import Target
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.reporting import comparison_table, count_summary, figure, html_table, paragraph, quantile_table, seed_summary, write_section, yes


def thesis_shares(thesis: pd.DataFrame, joints: Sequence[str] = JOINTS) -> dict[str, dict[str, tuple[float, str]]]:
    """Per joint: surviving neuron -> (summer share %, sign) from the thesis' results table (';'-separated cells)."""
    out = {}
    for j in joints:
        row = thesis.loc[j]
        out[j] = {n: (float(s), sg) for n, s, sg in zip(row["surviving_neurons"].split(";"),
                                                       row["summer_share_pct"].split(";"), row["signs"].split(";"))}
    return out


def comparison_rows(thesis: pd.DataFrame, records: Mapping[str, Mapping], targets: Mapping[str, Target], cfg: Mapping,
                    joints: Sequence[str] = JOINTS) -> list[dict]:
    """Thesis vs ours per joint: MSE, neurons kept, generations, samples per period."""
    rows = []
    for j in joints:
        th, rec = thesis.loc[j], records[j]
        pr, fin = rec["pruned"], rec[rec["final"]]
        n_thesis = len(th["surviving_neurons"].split(";"))
        rows += [
            {"quantity": f"{j} MSE, thesis protocol", "thesis": th["final_mse_deg2"], "ours": pr["mse_deg2"], "unit": "deg²",
             "match": yes(pr["mse_deg2"] <= th["final_mse_deg2"]), "better": "lower", "note": "at or below the thesis = match"},
            {"quantity": f"{j} MSE, refined (beyond)", "thesis": th["final_mse_deg2"], "ours": fin["mse_deg2"], "unit": "deg²",
             "match": yes(fin["mse_deg2"] < float(cfg["refine"]["threshold_deg2"])),
             "note": f"goal < {cfg['refine']['threshold_deg2']} deg²"},
            {"quantity": f"{j} neurons kept, thesis protocol", "thesis": n_thesis, "ours": len(pr["survivors"]), "unit": "",
             "match": yes(len(pr["survivors"]) <= n_thesis), "better": "lower",
             "note": ", ".join(pr["survivors"]) + f" (thesis {th['surviving_neurons'].replace(';', ', ')})"},
            {"quantity": f"{j} neurons kept, refined", "thesis": n_thesis, "ours": len(fin["survivors"]), "unit": "",
             "match": yes(len(fin["survivors"]) <= n_thesis), "note": ", ".join(fin["survivors"])},
            {"quantity": f"{j} generations of the first GA run", "thesis": f"≤ {int(th['max_generations'])}",
             "ours": rec["evolved"]["generations"], "unit": "",
             "match": yes(rec["evolved"]["generations"] <= int(th["max_generations"])),
             "note": f"stop below {th['stop_below_deg2']:g} deg² (ours: below {float(cfg['threshold_deg2']):g} deg² "
                     f"or after {int(cfg['max_generations'])} generations)"},
            {"quantity": f"{j} samples compared per period", "thesis": int(th["samples_per_period"]), "ours": targets[j].n,
             "unit": "", "match": yes(targets[j].n == int(th["samples_per_period"]))},
        ]
    return rows


def prune_rows(records: Mapping[str, Mapping], joints: Sequence[str] = JOINTS) -> list[dict]:
    """One row per pruning round of each joint (Figure 55)."""
    return [{"joint": j, "round": r["round"], "removed": ", ".join(r["removed"]),
             "MSE before": r["mse_before_deg2"], "MSE removed, not re-optimised": r["mse_removed_deg2"],
             "MSE re-optimised": r["mse_after_deg2"], "generations": r["generations"],
             "kept": yes(r["accepted"])} for j in joints for r in records[j]["prune_rounds"]]


def share_rows(results: Mapping[str, JointResult], thesis: Mapping[str, Mapping[str, tuple[float, str]]],
               joints: Sequence[str] = JOINTS) -> list[dict]:
    """Each survivor's summer weight and share, beside the thesis' share and sign (Figures 77-78)."""
    return [{"joint": j, "neuron": n, "A": results[j].signs[n], "share %": 100 * results[j].shares[n],
             "thesis share %": thesis[j].get(n, ("–", ""))[0], "thesis sign": thesis[j].get(n, ("", "–"))[1]}
            for j in joints for n in results[j].shares]


def gene_rows(records: Mapping[str, Mapping], joints: Sequence[str] = JOINTS) -> list[dict]:
    """The final genes of each joint in table16's layout."""
    return [{"gene": g, **{f"{j} final": records[j][records[j]["final"]]["genes"][g] for j in joints}} for g in GENE_NAMES]


def statistics_rows(stats: pd.DataFrame, thesis: pd.DataFrame, refine_goal_deg2: float,
                    joints: Sequence[str] = JOINTS) -> list[dict]:
    """Per joint over the seeds of statistics mode: MSE spread, how many met the thesis and the goal, neuron counts."""
    agg = []
    for j in joints:
        d = stats[stats.joint == j]
        th = float(thesis.loc[j, "final_mse_deg2"])
        agg.append({"joint": j, "seeds": len(d),
                    "thesis protocol MSE median": d.thesis_protocol_mse_deg2.median(),
                    "min": d.thesis_protocol_mse_deg2.min(), "max": d.thesis_protocol_mse_deg2.max(),
                    "≤ thesis": f"{(d.thesis_protocol_mse_deg2 <= th).sum()}/{len(d)}",
                    "neurons (thesis protocol)": count_summary(d.thesis_protocol_neurons),
                    "refined MSE median": d.final_mse_deg2.median(), "refined max": d.final_mse_deg2.max(),
                    "refined < goal": f"{(d.final_mse_deg2 < refine_goal_deg2).sum()}/{len(d)}",
                    "neurons (refined)": count_summary(d.final_neurons)})
    return agg


def section_parts(*, cfg: Mapping, thesis: pd.DataFrame, records: Mapping[str, Mapping], evolve_seconds: Mapping[str, float],
                  targets: Mapping[str, Target], results: Mapping[str, JointResult], combined: CombinedDesign, stride_s: float, frequency_hz: float,
                  n_neurons: int, h: float, tick_s: float, periods: int, playback_samples: int,
                  figures: Sequence[str], stats: pd.DataFrame | None = None,
                  statistics_figure: str = "results/human/fig_statistics.png") -> list[str]:
    """The HTML parts of the human section, in order; `figures` are survivors, spikes, trajectories, convergence, combined."""
    T = 1.0 / frequency_hz
    legs, cmse = combined.legs, combined.left_mse
    best_shift, osc_steps = legs.shift_steps, legs.oscillator_period_steps
    dev, dev_half, last = legs.deviation_deg, legs.half_period_deviation_deg, legs.last_period_deviation_deg
    rounds = prune_rows(records)
    ref = cfg["refine"]
    parts = [
        paragraph(
            f"Targets: the {cfg['leg']} leg of OpenSim's example subject01 (trial walk1, data/gait/README.md), averaged over "
            f"its complete strides by gait_ingest. Hip = hip flexion relative to the pelvis (GaitLab's HIP FLEXEXT analogue, "
            f"as the thesis used): the RedBot's pelvis cannot tilt, so this is also the robot's hip angle. Knee = 180 - knee "
            f"flexion. One stride ({stride_s:.3f} s) is time-scaled to the controller's {frequency_hz:g} Hz "
            f"({T:.4f} s) and sampled at n = round(T / {cfg['sample_spacing_s']} s) = {targets['hip'].n} points. "
            f"Fitness = MSE between those samples and the second simulated period of the scaled output (docs/human_controller.md)."),
        comparison_table(comparison_rows(thesis, records, targets, cfg),
                         caption="Thesis vs this project (thesis protocol = Figure 55 as published; refined = beyond the thesis)"),
        paragraph(
            f"Refinement (beyond the thesis): starting from the pruned network, the GA keeps running ({ref['restarts']} "
            f"restarts of at most {ref['max_generations']} generations, stop below {ref['threshold_deg2']} deg²) "
            f"and, while more neurons survive than the thesis kept (hip {ref['max_neurons']['hip']}, knee "
            f"{ref['max_neurons']['knee']}), the neuron with the smallest summer share is removed. Wall time of "
            f"evolution: hip {evolve_seconds['hip']:.1f} s, knee {evolve_seconds['knee']:.1f} s (seed {cfg['seed']}; Snakemake's job times)."),
        html_table(rounds, caption=f"Pruning rounds (Figure 55): |A_k| < {float(cfg['prune_fraction']):g} max|A| removed, "
                                   f"kept only below {float(cfg['accept_below_deg2']):g} deg²")
        if rounds else paragraph(f"No pruning round: no summer weight was below {float(cfg['prune_fraction']):g} max|A|."),
        html_table(share_rows(results, thesis_shares(thesis)),
                   caption="Surviving neurons: summer weight A, share of |A_k| x spikes (Figures 77-78)"),
        figure(figures[0], "Survivors' share of the summer and sign, ours vs the thesis (Figures 77-78)"),
        figure(figures[2], "Human target vs starting (table16) vs thesis-protocol vs final trajectories (Figures 79-80)"),
        figure(figures[1], "Spike trains of the survivors, weighted sum and filtered output (Figures 81-84)"),
        figure(figures[3], "Convergence: best MSE per GA generation over the whole protocol"),
        paragraph(
            f"Combined controller: hip and knee networks share one half-centre ({n_neurons} neurons); the right leg's copies are "
            f"inhibited by the other half-centre neuron, so they run half a period behind. Left-leg MSE of the combined run "
            f"(scale gains fixed by period 2, as in the fitness): hip {cmse['hip']:.3f}, knee {cmse['knee']:.3f} deg². "
            f"Both legs use the gains the fitness set (the evolved left leg's second period). The right leg equals the left "
            f"leg {best_shift * h:.3f} s later (half the oscillator's own period; T/2 = {T / 2:.3f} s) within hip "
            f"{dev['hip']:.2f}°, knee {dev['knee']:.2f}° from t = T (at exactly T/2: {dev_half['hip']:.2f}°, "
            f"{dev_half['knee']:.2f}°), and within {last['hip']:.2f}°, {last['knee']:.2f}° over the last period, "
            f"past the start-up transient; the half-centre's period is {osc_steps} steps, so the half-period shift is "
            f"{osc_steps // 2} or {osc_steps - osc_steps // 2} steps (docs/human_controller.md). "
            f"results/human/combined.csv has {tick_s * 1000:g} ms samples over "
            f"{periods} periods; results/human/playback_table.csv holds one period ({playback_samples} ticks of "
            f"{tick_s * 1000:g} ms) for a microcontroller to replay; recordings/combined.mcap and .rrd have spikes, "
            f"potentials, angles and the stick figure."),
        figure(figures[4], f"Combined controller: both legs, {tick_s * 1000:g} ms samples"),
        html_table(gene_rows(records), caption="Final genes (table16 layout)", digits=6),
    ]
    if stats is not None:
        parts += [html_table(statistics_rows(stats, thesis, float(ref["threshold_deg2"])),
                             caption=f"Statistics mode: seeds {seed_summary(cfg['statistics_seeds'])}"),
                  figure(statistics_figure, "MSE and surviving-neuron counts over seeds"),
                  html_table(quantile_table(stats, ["joint"], ["thesis_protocol_mse_deg2", "final_mse_deg2", "wall_time_s"]),
                             caption="MSE (deg^2) and wall time (s) per joint over the seeds: mean and quantiles")]
    return parts


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write the rule's outputs `out` (network, combined, playback, mcap, rrd, figures, summary, section) from its
    inputs `inp` (thesis, cycle, runs, histories, evolve/seed job times, statistics) and the pipeline config."""
    cfg, ccfg = config["human"], config["controller"]
    thesis = pd.read_csv(inp["thesis"]).set_index("controller")
    settings = HumanSettings.from_config(config)
    hco, cycle, records = settings.hco, read_cycle(inp["cycle"]), load_run_records(inp["runs"])
    histories = {j: pd.read_csv(p).to_dict("records") for j, p in zip(JOINTS, inp["histories"])}
    targets = {j: settings.target(cycle, j) for j in JOINTS}
    initial = settings.initial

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
