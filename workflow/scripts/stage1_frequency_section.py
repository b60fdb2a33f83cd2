"""Rule stage1_frequency: figures, thesis-table replay and the report section of stage 1."""

import pandas as pd

from cpg import reporting as rp
from cpg.search.ga import THESIS_POPULATION
from cpg.search.objectives import STAGE1_GENES
from cpg.pipeline import setup
from cpg.plots.ga import plot_convergence, plot_seed_distributions, plot_statistics, plot_sweep
from cpg.protocols.sweeps import HISTORY_COLUMNS, STAGE1_COLUMNS, replay_stage1
from cpg.io.tables import read_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["stage1"]
out = smk.output
threshold = cfg["threshold_s2"]
threshold_text = f"{threshold:g}".replace("e-0", "e-").replace("e+0", "e+")  # 9e-06 -> 9e-6
THESIS_MAX_GENERATIONS = 3  # thesis Figure 58

table = read_table(smk.input.table, STAGE1_COLUMNS)
extra = read_table(smk.input.extra, STAGE1_COLUMNS)
history = read_table(smk.input.history, HISTORY_COLUMNS)
thesis = read_table(cfg["thesis_table"], ["frequency_hz", *STAGE1_GENES])
replays = {integ: replay_stage1(thesis, threshold=threshold, h=cfg["h_s"], integrator=integ) for integ in ("split", "joint")}
# table14 reprints table12 oscillators (same frequency, vthresh, a, b, d, tau) with a different ginc:
# replay those rows with table14's ginc (the thesis: its 0.5 Hz row, 0.0224 instead of 0.02)
SHARED = ["frequency_hz", "vthresh", "a", "b", "d", "tau"]
table14_path = smk.input.thesis_table14
table14 = read_table(table14_path, [*SHARED, "ginc"])
reprinted = thesis.merge(table14[[*SHARED, "ginc"]].rename(columns={"ginc": "ginc_table14"}), on=SHARED)
reprinted = reprinted[reprinted["ginc"] != reprinted["ginc_table14"]].drop_duplicates(SHARED)
reprint = reprinted.assign(ginc=reprinted["ginc_table14"])[thesis.columns]
reprint_replay = replay_stage1(reprint, threshold=threshold, h=cfg["h_s"], integrator=cfg["integrator"]) if len(reprint) else None
reprint_caption = "Table12's " + "; ".join(
    f"{r.frequency_hz:g} Hz row with table14's ginc = {r.ginc_table14:g} (table12: {r.ginc:g})" for r in reprinted.itertuples())
log(f"{table14_path}: {len(reprint)} reprinted table12 oscillator(s) with another ginc")

plot_sweep(table, x="frequency_hz", measured="measured_frequency_hz", desired="frequency_hz",
           genes=STAGE1_GENES, path=out.fig_sweep, title="stage 1: frequency",
           thesis=replays[cfg["integrator"]], thesis_max_generations=THESIS_MAX_GENERATIONS)
plot_convergence({"stage 1 (every frequency)": history}, out.fig_convergence, threshold=threshold, unit="s^2")

met = int((table["fitness_s2"] < threshold).sum())
rows = [
    dict(quantity=f"frequencies meeting fitness < {threshold_text} s^2", thesis=f"{len(thesis)}/{len(thesis)}",
         ours=f"{met}/{len(table)}", match="yes" if met == len(table) else "no"),
    dict(quantity="max generations per frequency", thesis=THESIS_MAX_GENERATIONS, ours=int(table["generations"].max()),
         match="yes" if table["generations"].max() <= THESIS_MAX_GENERATIONS else "no", better="lower",
         note=f"seed {smk.config['seed']}; over seeds see below"),
    dict(quantity="mean generations per frequency", thesis="–", ours=round(float(table["generations"].mean()), 2)),
    dict(quantity="worst |measured - desired| frequency", unit="Hz", thesis="–",
         ours=float((table["measured_frequency_hz"] - table["frequency_hz"]).abs().max())),
    dict(quantity="table12 rows reproducing in our simulator (split / joint RK4)", thesis=f"{len(thesis)}/{len(thesis)}",
         ours=f"{(replays['split']['reproduces'] == 'yes').sum()} / {(replays['joint']['reproduces'] == 'yes').sum()}",
         note="printed to 2 decimals: the slow rows cannot reproduce (docs/ga.md)"),
]
parts = [
    rp.paragraph(
        "OSCILLATIONS (docs/ga.md): the half-centre CPG1-CPG2 is evolved by the breeder GA (docs/ga.md) for every "
        f"frequency in turn, each seeded by the previous frequency's best (behavioural memory), from the table10 "
        f"trial solution; stop at fitness < {threshold_text} s^2 or after {cfg['max_generations']} generations; "
        f"population {cfg['ga'].get('population', THESIS_POPULATION)}, seed {smk.config['seed']}, integrator {cfg['integrator']}."),
    rp.comparison_table(rows),
    rp.figure(out.fig_sweep, "Figures 56-58 equivalent: measured vs desired frequency (x: the thesis' table12 "
              "replayed), parameter magnitudes, generations per frequency."),
    rp.figure(out.fig_convergence, "Best fitness per generation, every frequency."),
    rp.html_table(table, caption="Stage-1 results (results/stage1/frequency_table.csv; full precision in the CSV)"),
    rp.html_table(replays["split"].merge(replays["joint"], on="frequency_hz", suffixes=(" split", " joint")),
                  caption="Replay of the thesis' table12 through our simulator"),
]
if reprint_replay is not None:
    parts.append(rp.html_table(reprint_replay, caption=reprint_caption))
if len(extra):
    parts.append(rp.html_table(extra, caption="Beyond the thesis: frequencies off the grid (stage1.extra_frequencies_hz), "
                                              "each seeded by the nearest grid oscillator"))
if smk.input.get("statistics"):
    stats = read_table(smk.input.statistics, ["frequency_hz", "success_rate", "generations_median", "generations_max"])
    plot_statistics(stats, out.fig_statistics, label="frequency_hz", thesis_max_generations=THESIS_MAX_GENERATIONS)
    parts += [
        rp.paragraph(f"Statistics mode: the whole of stage 1 repeated with seeds 0..{int(stats['seeds'].max()) - 1} "
                     "(the thesis reports one run)."),
        rp.figure(out.fig_statistics, "Success rate and generations per frequency over the seeds."),
        rp.html_table(stats, caption="Per-target statistics over seeds"),
    ]
    # distributions over the seeds: box plots and quantiles, one row per frequency whatever the seed count
    runs = read_table(smk.input.runs, ["seed", "frequency_hz", "generations", "fitness_s2"])
    plot_seed_distributions(runs, out.fig_distributions, label="frequency_hz", threshold=threshold,
                            fitness="fitness_s2", unit="s^2")
    parts += [
        rp.figure(out.fig_distributions, "Generations and best fitness per frequency over the seeds."),
        rp.html_table(rp.quantile_table(runs, ["frequency_hz"], ["generations"]),
                      caption="Generations per frequency over the seeds: mean and quantiles"),
    ]
rp.write_section(out.section, "stage1", "Stage 1: evolving the oscillator frequency", *parts)
log(f"section written: {met}/{len(table)} met")
