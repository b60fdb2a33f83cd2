"""Stage 1's report section (OSCILLATIONS, thesis 15.1.1): figures, the replay of the thesis' table12 (and the
table12 rows table14 reprints with another ginc), the tables and, in statistics mode, the over-seeds figures; the
rows and text are `cpg.protocols.stage1_frequency_report`."""

from __future__ import annotations

from typing import Any, Callable, Mapping

from cpg import reporting as rp
from cpg.io.tables import read_table
from cpg.plots.ga import plot_convergence, plot_seed_distributions, plot_statistics, plot_sweep
from cpg.protocols import stage1_frequency_report as s1
from cpg.protocols.sweeps import HISTORY_COLUMNS, STAGE1_COLUMNS, replay_stage1
from cpg.search.ga import THESIS_POPULATION
from cpg.search.objectives import STAGE1_GENES


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]` and the figures of `out` from the rule's inputs `inp` (table, extra, history,
    thesis_table14 and, in statistics mode, statistics and runs) and the pipeline config."""
    cfg, seed = config["stage1"], config["seed"]
    threshold = cfg["threshold_s2"]
    table, extra = read_table(inp["table"], STAGE1_COLUMNS), read_table(inp["extra"], STAGE1_COLUMNS)
    history = read_table(inp["history"], HISTORY_COLUMNS)
    thesis = read_table(cfg["thesis_table"], ["frequency_hz", *STAGE1_GENES])
    replays = {integ: replay_stage1(thesis, threshold=threshold, h=cfg["h_s"], integrator=integ) for integ in ("split", "joint")}
    reprint, reprint_caption = s1.reprinted_rows(thesis, read_table(inp["thesis_table14"], [*s1.SHARED, "ginc"]))
    reprint_replay = replay_stage1(reprint, threshold=threshold, h=cfg["h_s"], integrator=cfg["integrator"]) if len(reprint) else None
    log(f"{inp['thesis_table14']}: {len(reprint)} reprinted table12 oscillator(s) with another ginc")

    plot_sweep(table, x="frequency_hz", measured="measured_frequency_hz", desired="frequency_hz", genes=STAGE1_GENES, path=out["fig_sweep"],
               title="stage 1: frequency", thesis=replays[cfg["integrator"]], thesis_max_generations=s1.THESIS_MAX_GENERATIONS)
    plot_convergence({"stage 1 (every frequency)": history}, out["fig_convergence"], threshold=threshold, unit="s^2")
    parts = [
        s1.introduction(threshold, cfg["max_generations"], cfg["ga"].get("population", THESIS_POPULATION), seed, cfg["integrator"]),
        rp.comparison_table(s1.comparison_rows(table, thesis, replays, threshold, seed)),
        rp.figure(out["fig_sweep"], "Figures 56-58 equivalent: measured vs desired frequency (x: the thesis' table12 "
                  "replayed), parameter magnitudes, generations per frequency."),
        rp.figure(out["fig_convergence"], "Best fitness per generation, every frequency."),
        rp.html_table(table, caption="Stage-1 results (results/stage1/frequency_table.csv; full precision in the CSV)"),
        rp.html_table(replays["split"].merge(replays["joint"], on="frequency_hz", suffixes=(" split", " joint")),
                      caption="Replay of the thesis' table12 through our simulator"),
    ]
    parts += [rp.html_table(reprint_replay, caption=reprint_caption)] if reprint_replay is not None else []
    parts += [rp.html_table(extra, caption="Beyond the thesis: frequencies off the grid (stage1.extra_frequencies_hz), "
                                           "each seeded by the nearest grid oscillator")] if len(extra) else []
    if inp.get("statistics"):
        stats = read_table(inp["statistics"], ["frequency_hz", "success_rate", "generations_median", "generations_max"])
        plot_statistics(stats, out["fig_statistics"], label="frequency_hz", thesis_max_generations=s1.THESIS_MAX_GENERATIONS)
        runs = read_table(inp["runs"], ["seed", "frequency_hz", "generations", "fitness_s2"])  # one row per frequency and seed
        plot_seed_distributions(runs, out["fig_distributions"], label="frequency_hz", threshold=threshold, fitness="fitness_s2", unit="s^2")
        parts += [rp.paragraph(f"Statistics mode: the whole of stage 1 repeated with seeds 0..{int(stats['seeds'].max()) - 1} "
                               "(the thesis reports one run)."),
                  rp.figure(out["fig_statistics"], "Success rate and generations per frequency over the seeds."),
                  rp.html_table(stats, caption="Per-target statistics over seeds"),
                  rp.figure(out["fig_distributions"], "Generations and best fitness per frequency over the seeds."),
                  rp.html_table(rp.quantile_table(runs, ["frequency_hz"], ["generations"]),
                                caption="Generations per frequency over the seeds: mean and quantiles")]
    rp.write_section(out["section"], "stage1", "Stage 1: evolving the oscillator frequency", *parts)
    log(f"section written: {int((table['fitness_s2'] < threshold).sum())}/{len(table)} met")
