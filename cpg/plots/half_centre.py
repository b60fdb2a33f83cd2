"""Figures of the half-centre stage (thesis Figures 13-15, 18-28), from library results."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cpg.protocols.half_centre import HCOCycles, RK4Check, SearchRepeat, SteppedRun  # noqa: E402
from cpg.sim.kernel import SimResult  # noqa: E402
from cpg.plots.save import save_figure  # noqa: E402

COLOURS = ("tab:blue", "tab:red")


_save = partial(save_figure, dpi=100, tight_layout=True)


def plot_rk4(check: RK4Check, path: str | Path) -> None:
    """Figure 13: RK4 solution of dx/dt = x against e^t, and its error."""
    fig, (ax, err) = plt.subplots(2, 1, figsize=(6, 5), sharex=True, height_ratios=(3, 1.3))
    ax.plot(check.t, check.exact, lw=3, alpha=0.5, label="exact, x = exp(t)")
    ax.plot(check.t, check.x, "--", label=f"RK4, h = {check.t[1] - check.t[0]:g} s")
    ax.set_ylabel("x")
    ax.legend()
    err.semilogy(check.t[1:], np.abs(check.x - check.exact)[1:] / check.exact[1:])
    err.set_ylabel("relative error")
    err.set_xlabel("time (s)")
    _save(fig, path)


def plot_stepped_runs(runs: Mapping[str, SteppedRun], path: str | Path) -> None:
    """Figures 14-15: membrane potential, adaptation and tonic input, one column per demo."""
    fig, axes = plt.subplots(3, len(runs), figsize=(5 * len(runs), 6), sharex=True, squeeze=False)
    for col, (title, run) in enumerate(runs.items()):
        t = run.t
        axes[0, col].plot(t, run.result.v[0, :, 0], lw=0.8)
        axes[0, col].set_title(title)
        axes[1, col].plot(t, run.result.g[0, :, 0], color="tab:orange")
        axes[2, col].plot(t, run.a, color="tab:green")
        axes[2, col].set_xlabel("time (s)")
    for row, label in enumerate(("membrane potential v", "adaptation g (K conc.)", "tonic input a")):
        axes[row, 0].set_ylabel(label)
    _save(fig, path)


def plot_hco(result: SimResult, names: Sequence[str], title: str, path: str | Path) -> None:
    """Figures 18-20 / 21-23: potentials, spike trains and adaptation of a half-centre."""
    t = np.arange(result.raster.shape[1]) * result.h
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, name in enumerate(names):
        axes[0].plot(t, result.v[0, :, i], lw=0.7, color=COLOURS[i], label=name)
        spikes = np.flatnonzero(result.raster[0, :, i]) * result.h
        axes[1].vlines(spikes, i, i + 0.8, color=COLOURS[i], lw=0.7, label=name)
        axes[2].plot(t, result.g[0, :, i], color=COLOURS[i], label=name)
    axes[0].set_ylabel("membrane potential v")
    axes[0].set_title(title)
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].set_yticks([0.4, 1.4], list(names))
    axes[1].set_ylabel("spikes")
    axes[2].set_ylabel("adaptation g (K conc.)")
    axes[2].set_xlabel("time (s)")
    _save(fig, path)


def plot_cycle_frequencies(cycles: Mapping[str, HCOCycles], thesis_hz: Mapping[str, float], path: str | Path) -> None:
    """Frequency of each complete cycle against its onset time, with the thesis' values."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for (label, cy), colour in zip(cycles.items(), ("tab:purple", "tab:green", "tab:blue", "tab:red")):
        ax.plot(cy.onsets_s[:-1], cy.frequency_hz, "o-", color=colour, label=f"{label} (this project)")
        if np.isfinite(cy.steady_from_s):
            ax.axvline(cy.steady_from_s, color=colour, ls=":", lw=1)
    for (label, hz), ls in zip(thesis_hz.items(), ("--", "-.", ":")):
        ax.axhline(hz, color="grey", ls=ls, lw=1, label=f"thesis: {label}")
    ax.set_xlabel("cycle onset (s)")
    ax.set_ylabel("cycle frequency (Hz)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_spike_counts(repeats: Sequence[SearchRepeat], targets: tuple[int, int], path: str | Path) -> None:
    """Figures 24-27: spike counts of every final solution of each NSGA-II repeat."""
    cols = 2
    rows = (len(repeats) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(11, 3.2 * rows), squeeze=False)
    for ax, (k, rep) in zip(axes.flat, enumerate(repeats)):
        x = np.arange(1, len(rep.n1) + 1)
        ax.bar(x - 0.2, rep.n1, 0.4, label="t <= 0.168 s")
        ax.bar(x + 0.2, rep.n2, 0.4, label="0.168 < t <= 0.334 s")
        ax.axhline(targets[0], color="tab:blue", ls="--", lw=0.8)
        ax.axhline(targets[1], color="tab:orange", ls="--", lw=0.8)
        b = rep.best
        ax.annotate(f"best {rep.n1[b]}/{rep.n2[b]}", (x[b], max(rep.n1[b], rep.n2[b])), ha="center", va="bottom", fontsize=8)
        ax.set_title(f"repeat {k + 1} (seed {rep.seed})")
        ax.set_xticks(x)
        ax.set_xlabel("solution")
        ax.set_ylabel("number of spikes")
    for ax in list(axes.flat)[len(repeats):]:
        ax.set_visible(False)
    axes[0, 0].legend(fontsize=8)
    _save(fig, path)


def plot_convergence(repeats: Sequence[SearchRepeat], path: str | Path) -> None:
    """Best f1 + f2 of each generation's population, per repeat."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, rep in enumerate(repeats):
        ax.plot(np.arange(1, len(rep.best_per_generation) + 1), rep.best_per_generation, "o-", label=f"repeat {k + 1}")
    ax.set_xlabel("generation")
    ax.set_ylabel("best (15-n1)^2 + (5-n2)^2")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_spike_trains(result: SimResult, names: Sequence[str], t_end: float, title: str, path: str | Path) -> None:
    """Figure 28: the spike trains of a half-centre over the first `t_end` seconds."""
    fig, ax = plt.subplots(figsize=(8, 2.8))
    k_end = int(round(t_end / result.h)) + 1
    for i, name in enumerate(names):
        spikes = np.flatnonzero(result.raster[0, :k_end, i]) * result.h
        ax.vlines(spikes, i, i + 0.8, color=COLOURS[i], lw=0.8)
    ax.set_yticks([0.4, 1.4], list(names))
    ax.set_xlim(0, t_end)
    ax.set_xlabel("time (s)")
    ax.set_title(title)
    _save(fig, path)
