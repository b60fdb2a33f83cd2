"""Stage 2's report section (PHASES, thesis 15.1.2 against this project's sweeps): the rows of the thesis-vs-ours
table and the text; `write` (the section rule's body) draws one figure and table per sweep, replays the thesis'
tables 13 and 14 on the table12 oscillators and adds, in statistics mode, the over-seeds figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from cpg import reporting as rp
from cpg.io.tables import read_table
from cpg.pipeline import job_seconds
from cpg.plots.ga import plot_convergence, plot_seed_distributions, plot_statistics, plot_sweep
from cpg.protocols.sweeps import HISTORY_COLUMNS, STAGE2_COLUMNS, best_phase_fitness, oscillators_from_table, replay_stage2
from cpg.search.objectives import STAGE2_GENES

#: the thesis' generations per stage-2 target (15.1.2, Figures 63, 64, 69, 70): at most 4, about 2 on average
THESIS_MAX_GENERATIONS, THESIS_MEAN_GENERATIONS = 4, 2
#: this project's goal for stages 1 and 2 of the thesis grid on 2 cores (s)
GRID_TIME_TARGET_S = 120.0


def best_possible(df: pd.DataFrame, h: float) -> np.ndarray:
    """Per row, the lowest fitness whole steps of h allow at its (frequency, phase) target."""
    return np.array([best_phase_fitness(f, p, h) for f, p in zip(df["frequency_hz"], df["phase_deg"])])


def introduction(threshold: float, max_generations: int, h: float) -> str:
    return rp.paragraph(
        "PHASES (docs/ga.md): CPG3's six parameters and I23 are evolved for each (frequency, phase) target with CPG1/CPG2 "
        "fixed at this project's stage-1 oscillator; the first target starts from that frequency's oscillator genes, "
        f"every later one from the previous best. Stop at fitness < {threshold:g} deg^2 or after {max_generations} "
        f"generations. Event times are whole {h * 1000:g} ms steps, so the phase moves in steps of 360 f h degrees: a target "
        "whose nearest reachable phase is more than 1 deg away cannot meet the threshold (the 'best possible' column).")


class GridTally:
    """Generations of the feasible thesis-grid targets and the names of the infeasible ones, over sweeps."""

    def __init__(self) -> None:
        self.generations: list[int] = []
        self.infeasible: list[str] = []


def sweep_row(name: str, df: pd.DataFrame, spec: Mapping, threshold: float, h: float, grid: GridTally) -> dict:
    """One sweep's "targets met" row; its thesis-grid targets are added to `grid`."""
    met = int((df["fitness_deg2"] < threshold).sum())
    limit = best_possible(df, h)
    feasible = limit < threshold
    at_limit = int(np.isclose(df["fitness_deg2"], limit, rtol=1e-9, atol=1e-12)[~feasible].sum())
    if spec["thesis_grid"]:
        grid.generations += df["generations"][feasible].tolist()
        grid.infeasible += [f"{name} {f:g} Hz/{p:g} deg" for f, p in zip(df["frequency_hz"][~feasible], df["phase_deg"][~feasible])]
    return dict(quantity=f"{name}: targets met (< {threshold:g} deg^2)", thesis="all" if spec["thesis_grid"] else "–",
                ours=f"{met}/{len(df)}" + (f" (+{at_limit} at the best possible)" if at_limit else ""),
                match="yes" if met + at_limit == len(df) and met >= feasible.sum() else "no",
                note=f"max {int(df['generations'].max())}, mean {df['generations'].mean():.2f} generations; "
                     f"I23 x {spec['i23_scale']:g}")


def grid_rows(grid: GridTally, h: float, t13: pd.DataFrame, replay13: pd.DataFrame, t14: pd.DataFrame,
              replay14: pd.DataFrame) -> list[dict]:
    """Generations on the thesis grid against the thesis', and the replays of its tables 13 and 14."""
    gens = grid.generations
    return [
        dict(quantity="max generations per feasible thesis-grid target", thesis=THESIS_MAX_GENERATIONS,
             ours=int(max(gens)), match="yes" if max(gens) <= THESIS_MAX_GENERATIONS else "no", better="lower",
             note=f"infeasible at h = {h * 1000:g} ms (run to max generations): " + (", ".join(grid.infeasible) or "none")),
        dict(quantity="mean generations per feasible thesis-grid target", thesis=THESIS_MEAN_GENERATIONS,
             ours=round(float(np.mean(gens)), 2),
             match="yes" if np.mean(gens) <= THESIS_MEAN_GENERATIONS else "no", better="lower"),
        dict(quantity="table13 rows reproducing on the table12 oscillators", thesis=f"{len(t13)}/{len(t13)}",
             ours=f"{(replay13['reproduces'] == 'yes').sum()}/{len(t13)}"),
        dict(quantity="table14 rows reproducing (I23 x 1000)", thesis=f"{len(t14)}/{len(t14)}",
             ours=f"{(replay14['reproduces'] == 'yes').sum()}/{len(t14)}"),
    ]


def grid_time_row(stage1_seconds: float, sweep_seconds: Mapping[str, float], sweeps: Mapping[str, Mapping]) -> dict:
    """Wall time of the thesis grid: the stage-1 sweep job and the thesis-grid stage-2 sweep jobs, summed."""
    grid_sweeps = [name for name in sweep_seconds if sweeps[name]["thesis_grid"]]
    seconds = stage1_seconds + sum(sweep_seconds[name] for name in grid_sweeps)
    return dict(quantity="wall time of the thesis grid, stages 1 and 2 (s)", thesis="–", ours=round(seconds, 1),
                match="yes" if seconds < GRID_TIME_TARGET_S else "no",
                note=f"sum of the stage-1 sweep job and {len(grid_sweeps)} stage-2 sweep jobs run one after another "
                     f"(an upper bound for 2 cores); goal < {GRID_TIME_TARGET_S:g} s")


def target_labels(df: pd.DataFrame) -> list[str]:
    return [f"{s}:{f:g}Hz/{p:g}" for s, f, p in zip(df["sweep"], df["frequency_hz"], df["phase_deg"])]


def statistics_text(stats: pd.DataFrame, threshold: float) -> str:
    """The statistics-mode summary over seeds (`stats` with its best_possible_deg2 column)."""
    feasible = stats["best_possible_deg2"] < threshold
    return rp.paragraph(
        f"Statistics mode over {int(stats['seeds'].max())} seeds (each seed: stage 1 and every sweep): "
        f"success rate over feasible targets {stats.loc[feasible, 'success_rate'].mean():.3f}; "
        f"generations median of medians {stats['generations_median'].median():g}, "
        f"max {int(stats['generations_max'].max())}.")


def sweep_axis(df: pd.DataFrame) -> str:
    """The x axis of a sweep's figure: phase when one frequency has several targets, else frequency."""
    return "phase_deg" if df["frequency_hz"].nunique() == 1 and len(df) > 1 else "frequency_hz"


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]`, the per-sweep figures beside it and the figures of `out` from the rule's inputs `inp`
    (sweeps, histories, sweep_job_times, stage1_job_time and, in statistics mode, statistics and runs)."""
    cfg = config["stage2"]
    h, integrator = config["stage1"]["h_s"], config["stage1"]["integrator"]
    threshold = cfg["threshold_deg2"]
    figdir = Path(out["section"]).parent

    tables = {Path(p).stem: read_table(p, STAGE2_COLUMNS) for p in inp["sweeps"]}
    histories = {Path(p).stem: read_table(p, HISTORY_COLUMNS) for p in inp["histories"]}
    thesis_osc = oscillators_from_table(read_table(config["stage1"]["thesis_table"], ["frequency_hz"]), config["stage1"]["thesis_table"])
    t13 = read_table(cfg["thesis_tables"]["phase"], ["frequency_hz", "phase_deg", *STAGE2_GENES])
    t14 = read_table(cfg["thesis_tables"]["phase_i23x1000"], ["frequency_hz", "phase_deg", *STAGE2_GENES])
    replay13 = replay_stage2(t13, thesis_osc, threshold=threshold, h=h, integrator=integrator)
    replay14 = replay_stage2(t14, thesis_osc, threshold=threshold, i23_scale=1000.0, h=h, integrator=integrator)

    parts, rows, grid = [introduction(threshold, cfg["max_generations"], h)], [], GridTally()
    for name, df in tables.items():
        spec, fig = cfg["sweeps"][name], figdir / f"fig_{name}.png"
        printed = {1: replay13, 1000: replay14}.get(spec["i23_scale"])
        thesis = None if printed is None else printed.merge(df[["frequency_hz", "phase_deg"]])
        if len(df) > 1:
            plot_sweep(df, x=sweep_axis(df), measured="measured_phase_deg", desired="phase_deg", genes=STAGE2_GENES, path=fig, title=name,
                       thesis=thesis if thesis is not None and len(thesis) else None, thesis_max_generations=THESIS_MAX_GENERATIONS)
            parts.append(rp.figure(fig, f"{name}: measured vs desired phase, |parameters| vs target, generations (Figures 59-70 / 87-94 equivalent)."))
        rows.append(sweep_row(name, df, spec, threshold, h, grid))
        parts.append(rp.html_table(df.assign(best_possible_deg2=best_possible(df, h)), caption=f"{name} (results/stage2/{name}.csv)"))
    rows += grid_rows(grid, h, t13, replay13, t14, replay14)
    sweep_seconds = {Path(p).stem.removeprefix("sweep_"): job_seconds(p) for p in inp["sweep_job_times"]}
    rows.append(grid_time_row(job_seconds(inp["stage1_job_time"]), sweep_seconds, cfg["sweeps"]))
    plot_convergence(histories, out["fig_convergence"], threshold=threshold, unit="deg^2")
    parts[1:1] = [rp.comparison_table(rows), rp.figure(out["fig_convergence"], "Best fitness per generation of every target, per sweep.")]
    parts += [rp.html_table(replay13.assign(best_possible_deg2=best_possible(replay13, h)),
                            caption="Replay of the thesis' table13 on the table12 oscillators"),
              rp.html_table(replay14.assign(best_possible_deg2=best_possible(replay14, h)),
                            caption="Replay of the thesis' table14 (its I23 x 1000) on the table12 oscillators")]
    if inp.get("statistics"):
        stats = read_table(inp["statistics"], ["frequency_hz", "phase_deg", "success_rate", "generations_median", "generations_max"])
        stats = stats.assign(best_possible_deg2=best_possible(stats, h), target=target_labels(stats))
        plot_statistics(stats, out["fig_statistics"], label="target", thesis_max_generations=THESIS_MAX_GENERATIONS)
        runs = read_table(inp["runs"], ["seed", "frequency_hz", "phase_deg", "generations", "fitness_deg2", "sweep"], text=("sweep",))
        runs = runs.assign(target=target_labels(runs))  # distributions over the seeds: box plots per target, quantiles per sweep
        plot_seed_distributions(runs, out["fig_distributions"], label="target", threshold=threshold, fitness="fitness_deg2", unit="deg^2")
        parts += [statistics_text(stats, threshold), rp.figure(out["fig_statistics"], "Success rate and generations per target over the seeds."),
                  rp.html_table(stats.drop(columns="target"), caption="Per-target statistics over seeds"),
                  rp.figure(out["fig_distributions"], "Generations and best fitness per target over the seeds."),
                  rp.html_table(rp.quantile_table(runs, ["sweep"], ["generations", "fitness_deg2"]),
                                caption="Per sweep, all its targets and seeds: mean and quantiles")]
    rp.write_section(out["section"], "stage2", "Stage 2: evolving the hip-to-knee phase", *parts)
    log("section written")
