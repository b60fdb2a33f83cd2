"""Rule stage2_phase: figures, thesis-table replay and the report section of stage 2."""

from pathlib import Path

import numpy as np
import pandas as pd

from cpg import reporting as rp
from cpg.search.objectives import STAGE2_GENES
from cpg.pipeline import job_seconds, setup
from cpg.plots.ga import plot_convergence, plot_seed_distributions, plot_statistics, plot_sweep
from cpg.protocols.sweeps import (HISTORY_COLUMNS, STAGE1_COLUMNS, STAGE2_COLUMNS, best_phase_fitness, oscillators_from_table,
                        replay_stage2)
from cpg.io.tables import read_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["stage2"]
h = smk.config["stage1"]["h_s"]
integrator = smk.config["stage1"]["integrator"]
out = smk.output
threshold = cfg["threshold_deg2"]
THESIS_MAX_GENERATIONS, THESIS_MEAN_GENERATIONS = 4, 2  # thesis 15.1.2 (Figures 63, 64, 69, 70)
GRID_TIME_TARGET_S = 120.0  # this project's goal for stages 1 and 2 of the thesis grid on 2 cores
figdir = Path(out.section).parent

tables = {Path(p).stem: read_table(p, STAGE2_COLUMNS) for p in smk.input.sweeps}
histories = {Path(p).stem: read_table(p, HISTORY_COLUMNS) for p in smk.input.histories}
thesis12 = read_table(smk.config["stage1"]["thesis_table"], ["frequency_hz"])
thesis_osc = oscillators_from_table(thesis12, smk.config["stage1"]["thesis_table"])
t13 = read_table(cfg["thesis_tables"]["phase"], ["frequency_hz", "phase_deg", *STAGE2_GENES])
t14 = read_table(cfg["thesis_tables"]["phase_i23x1000"], ["frequency_hz", "phase_deg", *STAGE2_GENES])
replay13 = replay_stage2(t13, thesis_osc, threshold=threshold, h=h, integrator=integrator)
replay14 = replay_stage2(t14, thesis_osc, threshold=threshold, i23_scale=1000.0, h=h, integrator=integrator)


def limit(df):
    return np.array([best_phase_fitness(f, p, h) for f, p in zip(df["frequency_hz"], df["phase_deg"])])


parts = [rp.paragraph(
    "PHASES (docs/ga.md): CPG3's six parameters and I23 are evolved for each (frequency, phase) target with CPG1/CPG2 "
    "fixed at this project's stage-1 oscillator; the first target starts from that frequency's oscillator genes, "
    f"every later one from the previous best. Stop at fitness < {threshold:g} deg^2 or after {cfg['max_generations']} "
    f"generations. Event times are whole {h * 1000:g} ms steps, so the phase moves in steps of 360 f h degrees: a target "
    "whose nearest reachable phase is more than 1 deg away cannot meet the threshold (the 'best possible' column).")]
rows, grid_gens, infeasible = [], [], []
for name, df in tables.items():
    spec = cfg["sweeps"][name]
    x = "phase_deg" if df["frequency_hz"].nunique() == 1 and len(df) > 1 else "frequency_hz"
    fig = figdir / f"fig_{name}.png"
    printed = {1: replay13, 1000: replay14}.get(spec["i23_scale"])
    thesis = None if printed is None else printed.merge(df[["frequency_hz", "phase_deg"]])
    if len(df) > 1:
        plot_sweep(df, x=x, measured="measured_phase_deg", desired="phase_deg", genes=STAGE2_GENES, path=fig,
                   title=name, thesis=thesis if thesis is not None and len(thesis) else None, thesis_max_generations=THESIS_MAX_GENERATIONS)
    met = int((df["fitness_deg2"] < threshold).sum())
    feasible = limit(df) < threshold
    at_limit = int(np.isclose(df["fitness_deg2"], limit(df), rtol=1e-9, atol=1e-12)[~feasible].sum())
    if spec["thesis_grid"]:
        grid_gens += df["generations"][feasible].tolist()
        infeasible += [f"{name} {f:g} Hz/{p:g} deg" for f, p in zip(df["frequency_hz"][~feasible], df["phase_deg"][~feasible])]
    rows.append(dict(quantity=f"{name}: targets met (< {threshold:g} deg^2)", thesis="all" if spec["thesis_grid"] else "–",
                     ours=f"{met}/{len(df)}" + (f" (+{at_limit} at the best possible)" if at_limit else ""),
                     match="yes" if met + at_limit == len(df) and met >= feasible.sum() else "no",
                     note=f"max {int(df['generations'].max())}, mean {df['generations'].mean():.2f} generations; "
                          f"I23 x {spec['i23_scale']:g}"))
    shown = df.assign(best_possible_deg2=limit(df))
    if len(df) > 1:
        parts.append(rp.figure(fig, f"{name}: measured vs desired phase, |parameters| vs target, generations "
                                    "(Figures 59-70 / 87-94 equivalent)."))
    parts.append(rp.html_table(shown, caption=f"{name} (results/stage2/{name}.csv)"))
rows += [
    dict(quantity="max generations per feasible thesis-grid target", thesis=THESIS_MAX_GENERATIONS,
         ours=int(max(grid_gens)), match="yes" if max(grid_gens) <= THESIS_MAX_GENERATIONS else "no", better="lower",
         note=f"infeasible at h = {h * 1000:g} ms (run to max generations): " + (", ".join(infeasible) or "none")),
    dict(quantity="mean generations per feasible thesis-grid target", thesis=THESIS_MEAN_GENERATIONS,
         ours=round(float(np.mean(grid_gens)), 2),
         match="yes" if np.mean(grid_gens) <= THESIS_MEAN_GENERATIONS else "no", better="lower"),
    dict(quantity="table13 rows reproducing on the table12 oscillators", thesis=f"{len(t13)}/{len(t13)}",
         ours=f"{(replay13['reproduces'] == 'yes').sum()}/{len(t13)}"),
    dict(quantity="table14 rows reproducing (I23 x 1000)", thesis=f"{len(t14)}/{len(t14)}",
         ours=f"{(replay14['reproduces'] == 'yes').sum()}/{len(t14)}"),
]


sweep_seconds = {Path(p).stem.removeprefix("sweep_"): job_seconds(p) for p in smk.input.sweep_job_times}
grid_sweeps = [name for name in sweep_seconds if cfg["sweeps"][name]["thesis_grid"]]
grid_seconds = job_seconds(smk.input.stage1_job_time) + sum(sweep_seconds[name] for name in grid_sweeps)
rows.append(dict(quantity="wall time of the thesis grid, stages 1 and 2 (s)", thesis="–", ours=round(grid_seconds, 1),
                 match="yes" if grid_seconds < GRID_TIME_TARGET_S else "no",
                 note=f"sum of the stage-1 sweep job and {len(grid_sweeps)} stage-2 sweep jobs run one after another "
                      f"(an upper bound for 2 cores); goal < {GRID_TIME_TARGET_S:g} s"))
plot_convergence(histories, out.fig_convergence, threshold=threshold, unit="deg^2")
parts.insert(1, rp.comparison_table(rows))
parts.insert(2, rp.figure(out.fig_convergence, "Best fitness per generation of every target, per sweep."))
parts += [
    rp.html_table(replay13.assign(best_possible_deg2=limit(replay13)),
                  caption="Replay of the thesis' table13 on the table12 oscillators"),
    rp.html_table(replay14.assign(best_possible_deg2=limit(replay14)),
                  caption="Replay of the thesis' table14 (its I23 x 1000) on the table12 oscillators"),
]
if smk.input.get("statistics"):
    stats = read_table(smk.input.statistics, ["frequency_hz", "phase_deg", "success_rate", "generations_median",
                                              "generations_max"])
    stats = stats.assign(best_possible_deg2=limit(stats),
                         target=[f"{s}:{f:g}Hz/{p:g}" for s, f, p in zip(stats["sweep"], stats["frequency_hz"], stats["phase_deg"])])
    plot_statistics(stats, out.fig_statistics, label="target", thesis_max_generations=THESIS_MAX_GENERATIONS)
    feasible = stats["best_possible_deg2"] < threshold
    parts += [
        rp.paragraph(f"Statistics mode over {int(stats['seeds'].max())} seeds (each seed: stage 1 and every sweep): "
                     f"success rate over feasible targets {stats.loc[feasible, 'success_rate'].mean():.3f}; "
                     f"generations median of medians {stats['generations_median'].median():g}, "
                     f"max {int(stats['generations_max'].max())}."),
        rp.figure(out.fig_statistics, "Success rate and generations per target over the seeds."),
        rp.html_table(stats.drop(columns="target"), caption="Per-target statistics over seeds"),
    ]
    # distributions over the seeds: box plots per target, quantiles per sweep (any seed count)
    runs = read_table(smk.input.runs, ["seed", "frequency_hz", "phase_deg", "generations", "fitness_deg2", "sweep"],
                      text=("sweep",))
    runs = runs.assign(target=[f"{s}:{f:g}Hz/{p:g}" for s, f, p in zip(runs["sweep"], runs["frequency_hz"], runs["phase_deg"])])
    plot_seed_distributions(runs, out.fig_distributions, label="target", threshold=threshold,
                            fitness="fitness_deg2", unit="deg^2")
    parts += [
        rp.figure(out.fig_distributions, "Generations and best fitness per target over the seeds."),
        rp.html_table(rp.quantile_table(runs, ["sweep"], ["generations", "fitness_deg2"]),
                      caption="Per sweep, all its targets and seeds: mean and quantiles"),
    ]
rp.write_section(out.section, "stage2", "Stage 2: evolving the hip-to-knee phase", *parts)
log("section written")
