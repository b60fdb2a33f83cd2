"""Stage 2's report section (PHASES, thesis 15.1.2): one figure and table per sweep, the replays of the thesis'
tables 13 and 14 on the table12 oscillators, the comparison rows (with the grid's and the sweeps' job times) and,
in statistics mode, the over-seeds figures; the rows and text are `cpg.protocols.stage2_phase_report`."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

from cpg import reporting as rp
from cpg.io.tables import read_table
from cpg.pipeline import job_seconds
from cpg.plots.ga import plot_convergence, plot_seed_distributions, plot_statistics, plot_sweep
from cpg.protocols import stage2_phase_report as s2
from cpg.protocols.sweeps import HISTORY_COLUMNS, STAGE2_COLUMNS, oscillators_from_table, replay_stage2
from cpg.search.objectives import STAGE2_GENES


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

    parts, rows, grid = [s2.introduction(threshold, cfg["max_generations"], h)], [], s2.GridTally()
    for name, df in tables.items():
        spec, fig = cfg["sweeps"][name], figdir / f"fig_{name}.png"
        printed = {1: replay13, 1000: replay14}.get(spec["i23_scale"])
        thesis = None if printed is None else printed.merge(df[["frequency_hz", "phase_deg"]])
        if len(df) > 1:
            plot_sweep(df, x=s2.sweep_axis(df), measured="measured_phase_deg", desired="phase_deg", genes=STAGE2_GENES, path=fig, title=name,
                       thesis=thesis if thesis is not None and len(thesis) else None, thesis_max_generations=s2.THESIS_MAX_GENERATIONS)
            parts.append(rp.figure(fig, f"{name}: measured vs desired phase, |parameters| vs target, generations (Figures 59-70 / 87-94 equivalent)."))
        rows.append(s2.sweep_row(name, df, spec, threshold, h, grid))
        parts.append(rp.html_table(df.assign(best_possible_deg2=s2.best_possible(df, h)), caption=f"{name} (results/stage2/{name}.csv)"))
    rows += s2.grid_rows(grid, h, t13, replay13, t14, replay14)
    sweep_seconds = {Path(p).stem.removeprefix("sweep_"): job_seconds(p) for p in inp["sweep_job_times"]}
    rows.append(s2.grid_time_row(job_seconds(inp["stage1_job_time"]), sweep_seconds, cfg["sweeps"]))
    plot_convergence(histories, out["fig_convergence"], threshold=threshold, unit="deg^2")
    parts[1:1] = [rp.comparison_table(rows), rp.figure(out["fig_convergence"], "Best fitness per generation of every target, per sweep.")]
    parts += [rp.html_table(replay13.assign(best_possible_deg2=s2.best_possible(replay13, h)),
                            caption="Replay of the thesis' table13 on the table12 oscillators"),
              rp.html_table(replay14.assign(best_possible_deg2=s2.best_possible(replay14, h)),
                            caption="Replay of the thesis' table14 (its I23 x 1000) on the table12 oscillators")]
    if inp.get("statistics"):
        stats = read_table(inp["statistics"], ["frequency_hz", "phase_deg", "success_rate", "generations_median", "generations_max"])
        stats = stats.assign(best_possible_deg2=s2.best_possible(stats, h), target=s2.target_labels(stats))
        plot_statistics(stats, out["fig_statistics"], label="target", thesis_max_generations=s2.THESIS_MAX_GENERATIONS)
        runs = read_table(inp["runs"], ["seed", "frequency_hz", "phase_deg", "generations", "fitness_deg2", "sweep"], text=("sweep",))
        runs = runs.assign(target=s2.target_labels(runs))  # distributions over the seeds: box plots per target, quantiles per sweep
        plot_seed_distributions(runs, out["fig_distributions"], label="target", threshold=threshold, fitness="fitness_deg2", unit="deg^2")
        parts += [s2.statistics_text(stats, threshold), rp.figure(out["fig_statistics"], "Success rate and generations per target over the seeds."),
                  rp.html_table(stats.drop(columns="target"), caption="Per-target statistics over seeds"),
                  rp.figure(out["fig_distributions"], "Generations and best fitness per target over the seeds."),
                  rp.html_table(rp.quantile_table(runs, ["sweep"], ["generations", "fitness_deg2"]),
                                caption="Per sweep, all its targets and seeds: mean and quantiles")]
    rp.write_section(out["section"], "stage2", "Stage 2: evolving the hip-to-knee phase", *parts)
    log("section written")
