"""Figures of the GA stages (thesis Figures 56-70 and 87-94), from the sweep tables."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from cpg.plots.save import save_figure  # noqa: E402


_save = partial(save_figure, dpi=100, tight_layout=True)


def plot_sweep(
    table: pd.DataFrame,
    *,
    x: str,
    measured: str,
    desired: str,
    genes: Sequence[str],
    path: str | Path,
    title: str,
    thesis: pd.DataFrame | None = None,
    thesis_max_generations: float | None = None,
) -> None:
    """Measured and desired vs the swept variable (with the thesis' printed rows replayed), |genes|, generations."""
    fig, (ax_m, ax_g, ax_n) = plt.subplots(1, 3, figsize=(15, 4.2))
    xs = table[x].to_numpy()
    ax_m.plot(xs, table[desired], "k:", lw=1.5, label="desired")
    ax_m.plot(xs, table[measured], "o-", ms=4, label="this project")
    if thesis is not None:
        ax_m.plot(thesis[x], thesis[measured], "x", ms=8, color="tab:red", label="thesis table, replayed")
    ax_m.set(xlabel=x, ylabel=measured, title=title)
    ax_m.legend(fontsize=8)
    for g in genes:
        ax_g.semilogy(xs, np.abs(table[g].to_numpy()), "o-", ms=3, label=g)
    ax_g.set(xlabel=x, ylabel="|parameter|", title="parameter magnitudes")
    ax_g.legend(fontsize=7, ncol=2)
    ax_n.bar(xs, table["generations"], width=0.6 * np.min(np.diff(xs)) if len(xs) > 1 else 0.5)
    if thesis_max_generations is not None:
        ax_n.axhline(thesis_max_generations, color="tab:red", ls="--", label=f"thesis max ({thesis_max_generations:g})")
        ax_n.legend(fontsize=8)
    ax_n.set(xlabel=x, ylabel="generations", title="generations to threshold")
    _save(fig, path)


def plot_convergence(histories: Mapping[str, pd.DataFrame], path: str | Path, *, threshold: float, unit: str) -> None:
    """Best fitness per generation of every target (one panel per sweep), log scale."""
    n = len(histories)
    fig, axes = plt.subplots(1, n, figsize=(4.5 * n, 3.8), squeeze=False)
    for ax, (name, hist) in zip(axes[0], histories.items()):
        keys = ["frequency_hz", "phase_deg"]
        for _, run in hist.groupby(keys, sort=False, dropna=False):
            best = np.maximum(run["best_fitness"].to_numpy(), 1e-30)
            ax.semilogy(run["generation"], best, "o-", ms=3, lw=1, alpha=0.7)
        ax.axhline(threshold, color="k", ls="--", lw=1, label="threshold")
        ax.set(xlabel="generation", ylabel=f"best fitness [{unit}]", title=name)
        ax.legend(fontsize=8)
    _save(fig, path)


def plot_statistics(stats: pd.DataFrame, path: str | Path, *, label: str, thesis_max_generations: float) -> None:
    """Success rate and generations (median, max) per target over seeds."""
    fig, (ax_s, ax_g) = plt.subplots(1, 2, figsize=(12, 3.8))
    pos = np.arange(len(stats))
    names = stats[label].astype(str).tolist()
    ax_s.bar(pos, stats["success_rate"])
    ax_s.set(ylabel="success rate", ylim=(0, 1.05), title=f"over {int(stats['seeds'].max())} seeds")
    ax_g.bar(pos - 0.2, stats["generations_median"], width=0.4, label="median")
    ax_g.bar(pos + 0.2, stats["generations_max"], width=0.4, label="max")
    ax_g.axhline(thesis_max_generations, color="tab:red", ls="--", label=f"thesis max ({thesis_max_generations:g})")
    ax_g.set(ylabel="generations")
    ax_g.legend(fontsize=8)
    for ax in (ax_s, ax_g):
        ax.set_xticks(pos, names, rotation=90, fontsize=6)
    _save(fig, path)


def plot_seed_distributions(runs: pd.DataFrame, path: str | Path, *, label: str, threshold: float, fitness: str,
                            unit: str) -> None:
    """Distributions over seeds per target: generations used and best fitness (box plots, any seed count)."""
    names = list(dict.fromkeys(runs[label].astype(str)))
    groups = [runs[runs[label].astype(str) == name] for name in names]
    fig, (ax_g, ax_f) = plt.subplots(2, 1, figsize=(max(8.0, 0.22 * len(names)), 6.5), sharex=True)
    pos = np.arange(1, len(names) + 1)
    ax_g.boxplot([g["generations"].to_numpy(float) for g in groups], positions=pos, widths=0.6, whis=(5, 95),
                 flierprops={"markersize": 2})
    ax_g.set(ylabel="generations", title=f"over {runs.groupby(label).size().max()} seeds (whiskers 5-95 %)")
    fitness_values = [np.maximum(g[fitness].to_numpy(float), 1e-12) for g in groups]
    ax_f.boxplot(fitness_values, positions=pos, widths=0.6, whis=(5, 95), flierprops={"markersize": 2})
    ax_f.axhline(threshold, color="tab:red", ls="--", label=f"threshold {threshold:g} {unit}")
    ax_f.set(yscale="log", ylabel=f"best fitness ({unit}; 0 drawn at 1e-12)")
    ax_f.legend(fontsize=8)
    ax_f.set_xticks(pos, names, rotation=90, fontsize=6)
    _save(fig, path)
