"""Stage 1's report section (OSCILLATIONS, thesis 15.1.1 against this project's sweep): the thesis-vs-ours rows, the
table12 rows table14 reprints with another ginc, the text; `write` (the section rule's body) draws the figures, replays
the thesis' table12, adds the tables and, in statistics mode, the over-seeds figures.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import pandas as pd

from cpg import reporting as rp
from cpg.io.tables import read_table
from cpg.plots.ga import plot_convergence, plot_seed_distributions, plot_statistics, plot_sweep
from cpg.protocols.sweeps import HISTORY_COLUMNS, STAGE1_COLUMNS, replay_stage1
from cpg.search.ga import THESIS_POPULATION
from cpg.search.objectives import STAGE1_GENES

#: the thesis' most generations any stage-1 frequency needed (Figure 58)
THESIS_MAX_GENERATIONS = 3
#: the oscillator columns table14 reprints from table12 (same frequency, vthresh, a, b, d, tau)
SHARED = ["frequency_hz", "vthresh", "a", "b", "d", "tau"]


def threshold_text(threshold: float) -> str:
    """The fitness threshold as printed: 9e-06 -> 9e-6."""
    return f"{threshold:g}".replace("e-0", "e-").replace("e+0", "e+")


def reprinted_rows(table12: pd.DataFrame, table14: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """table12's oscillators that table14 reprints with a different ginc (the thesis: its 0.5 Hz row,
    0.0224 instead of 0.02), carrying table14's ginc, and the caption of their replay."""
    both = table12.merge(table14[[*SHARED, "ginc"]].rename(columns={"ginc": "ginc_table14"}), on=SHARED)
    both = both[both["ginc"] != both["ginc_table14"]].drop_duplicates(SHARED)
    caption = "Table12's " + "; ".join(
        f"{r.frequency_hz:g} Hz row with table14's ginc = {r.ginc_table14:g} (table12: {r.ginc:g})" for r in both.itertuples())
    return both.assign(ginc=both["ginc_table14"])[table12.columns], caption


def comparison_rows(table: pd.DataFrame, thesis: pd.DataFrame, replays: Mapping[str, pd.DataFrame],
                    threshold: float, seed: int) -> list[dict]:
    """Frequencies met, generations against the thesis' Figure 58, frequency error, table12 replays."""
    met = int((table["fitness_s2"] < threshold).sum())
    n = len(thesis)
    return [
        dict(quantity=f"frequencies meeting fitness < {threshold_text(threshold)} s^2", thesis=f"{n}/{n}",
             ours=f"{met}/{len(table)}", match="yes" if met == len(table) else "no"),
        dict(quantity="max generations per frequency", thesis=THESIS_MAX_GENERATIONS, ours=int(table["generations"].max()),
             match="yes" if table["generations"].max() <= THESIS_MAX_GENERATIONS else "no", better="lower",
             note=f"seed {seed}; over seeds see below"),
        dict(quantity="mean generations per frequency", thesis="–", ours=round(float(table["generations"].mean()), 2)),
        dict(quantity="worst |measured - desired| frequency", unit="Hz", thesis="–",
             ours=float((table["measured_frequency_hz"] - table["frequency_hz"]).abs().max())),
        dict(quantity="table12 rows reproducing in our simulator (split / joint RK4)", thesis=f"{n}/{n}",
             ours=f"{(replays['split']['reproduces'] == 'yes').sum()} / {(replays['joint']['reproduces'] == 'yes').sum()}",
             note="printed to 2 decimals: the slow rows cannot reproduce (docs/ga.md)"),
    ]


def introduction(threshold: float, max_generations: int, population: int, seed: int, integrator: str) -> str:
    return rp.paragraph(
        "OSCILLATIONS (docs/ga.md): the half-centre CPG1-CPG2 is evolved by the breeder GA (docs/ga.md) for every "
        f"frequency in turn, each seeded by the previous frequency's best (behavioural memory), from the table10 "
        f"trial solution; stop at fitness < {threshold_text(threshold)} s^2 or after {max_generations} generations; "
        f"population {population}, seed {seed}, integrator {integrator}.")


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]` and the figures of `out` from the rule's inputs `inp` (table, extra, history,
    thesis_table14 and, in statistics mode, statistics and runs) and the pipeline config."""
    cfg, seed = config["stage1"], config["seed"]
    threshold = cfg["threshold_s2"]
    table, extra = read_table(inp["table"], STAGE1_COLUMNS), read_table(inp["extra"], STAGE1_COLUMNS)
    history = read_table(inp["history"], HISTORY_COLUMNS)
    thesis = read_table(cfg["thesis_table"], ["frequency_hz", *STAGE1_GENES])
    replays = {integ: replay_stage1(thesis, threshold=threshold, h=cfg["h_s"], integrator=integ) for integ in ("split", "joint")}
    reprint, reprint_caption = reprinted_rows(thesis, read_table(inp["thesis_table14"], [*SHARED, "ginc"]))
    reprint_replay = replay_stage1(reprint, threshold=threshold, h=cfg["h_s"], integrator=cfg["integrator"]) if len(reprint) else None
    log(f"{inp['thesis_table14']}: {len(reprint)} reprinted table12 oscillator(s) with another ginc")

    plot_sweep(table, x="frequency_hz", measured="measured_frequency_hz", desired="frequency_hz", genes=STAGE1_GENES, path=out["fig_sweep"],
               title="stage 1: frequency", thesis=replays[cfg["integrator"]], thesis_max_generations=THESIS_MAX_GENERATIONS)
    plot_convergence({"stage 1 (every frequency)": history}, out["fig_convergence"], threshold=threshold, unit="s^2")
    parts = [
        introduction(threshold, cfg["max_generations"], cfg["ga"].get("population", THESIS_POPULATION), seed, cfg["integrator"]),
        rp.comparison_table(comparison_rows(table, thesis, replays, threshold, seed)),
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
        plot_statistics(stats, out["fig_statistics"], label="frequency_hz", thesis_max_generations=THESIS_MAX_GENERATIONS)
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
