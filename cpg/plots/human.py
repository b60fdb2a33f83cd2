"""Figures of the human-like controller (thesis Figures 77-84 and ours), from library results."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cpg.protocols.human import Evaluation, JointController, Target  # noqa: E402
from cpg.plots.save import save_figure  # noqa: E402

JOINT_COLOURS = {"hip": "tab:blue", "knee": "tab:green"}


_save = partial(save_figure, dpi=100, tight_layout=True, crop=True)


def plot_survivors(shares: Mapping[str, Mapping[str, float]], signs: Mapping[str, Mapping[str, float]],
                   thesis: Mapping[str, Mapping[str, tuple[float, str]]], path: str | Path) -> None:
    """Figures 77-78: each surviving neuron's share of the summer and its sign, ours vs the thesis'."""
    joints = list(shares)
    fig, axes = plt.subplots(1, len(joints), figsize=(5.5 * len(joints), 3.6), squeeze=False)
    for ax, joint in zip(axes[0], joints):
        names = sorted(set(shares[joint]) | set(thesis.get(joint, {})), key=lambda n: int(n[3:]))
        x = np.arange(len(names))
        ours = [100 * shares[joint].get(n, 0.0) for n in names]
        theirs = [thesis.get(joint, {}).get(n, (0.0, ""))[0] for n in names]
        ax.bar(x - 0.2, ours, 0.4, color=JOINT_COLOURS.get(joint, "grey"), label="this project")
        ax.bar(x + 0.2, theirs, 0.4, color="lightgrey", edgecolor="k", label="thesis")
        for k, n in enumerate(names):
            if n in signs[joint]:
                ax.text(x[k] - 0.2, ours[k] + 1, "+" if signs[joint][n] > 0 else "-", ha="center", fontsize=12)
            if n in thesis.get(joint, {}):
                ax.text(x[k] + 0.2, theirs[k] + 1, thesis[joint][n][1], ha="center", fontsize=12)
        ax.set_xticks(x, names)
        ax.set_ylabel("share of the summer (%)")
        ax.set_title(f"{joint}: surviving neurons (sign of A above each bar)")
        ax.set_ylim(0, max(ours + theirs + [10]) * 1.2)
        ax.legend(fontsize=8)
    _save(fig, path)


def plot_spikes(runs: Mapping[str, tuple[Evaluation, JointController, Sequence[str]]], h: float,
                path: str | Path) -> None:
    """Figures 81-84: the survivors' spike trains and their weighted sum, per joint."""
    joints = list(runs)
    fig, axes = plt.subplots(2, len(joints), figsize=(6 * len(joints), 6), squeeze=False, sharex=True)
    for col, joint in enumerate(joints):
        ev, ctl, names = runs[joint]
        raster = ev.result.raster[0]
        t = np.arange(raster.shape[0]) * h
        ax = axes[0, col]
        for i, name in enumerate(names):
            steps = np.flatnonzero(raster[:, i])
            ax.vlines(t[steps], i + 0.6, i + 1.4, color="k" if i < 2 else JOINT_COLOURS.get(joint, "C0"), lw=0.8)
        ax.set_yticks(np.arange(1, len(names) + 1), names)
        ax.set_ylim(0.3, len(names) + 0.7)
        ax.invert_yaxis()
        ax.set_title(f"{joint}: spike trains (half-centre in black)")
        ax2 = axes[1, col]
        ax2.plot(t, ev.summed[0], lw=0.6, color="grey", label="weighted sum  sum A_k spikes_k")
        ax2.set_ylabel("summed signal")
        ax2.set_xlabel("time (s)")
        twin = ax2.twinx()
        twin.plot(t, ev.angle[0], color=JOINT_COLOURS.get(joint, "C0"), label="filtered, scaled (deg)")
        twin.set_ylabel("angle (deg)")
        ax2.set_title(f"{joint}: weighted sum and filtered output")
        lines = ax2.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax2.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="lower left")
    _save(fig, path)


def plot_trajectories(targets: Mapping[str, Target], curves: Mapping[str, Mapping[str, np.ndarray]],
                      mses: Mapping[str, Mapping[str, float]], path: str | Path) -> None:
    """Figures 79-80: target vs starting vs evolved trajectories over the compared period."""
    joints = list(targets)
    fig, axes = plt.subplots(1, len(joints), figsize=(6 * len(joints), 3.8), squeeze=False)
    styles = {"start (table16)": ":", "thesis protocol": "--", "final": "-"}
    for ax, joint in zip(axes[0], joints):
        tgt = targets[joint]
        pct = 100 * tgt.t_s * tgt.frequency_hz
        ax.plot(pct, tgt.angle_deg, "k", lw=3, alpha=0.35, label=f"human ({tgt.leg} {joint})")
        for label, y in curves[joint].items():
            ax.plot(pct, y, styles.get(label, "-"), label=f"{label}: MSE {mses[joint][label]:.2f} deg²")
        ax.set_xlabel("gait cycle (%) of the second simulated period")
        ax.set_ylabel("angle (deg)")
        ax.set_title(f"{joint}")
        ax.legend(fontsize=8)
    _save(fig, path)


def plot_convergence(histories: Mapping[str, Sequence[Mapping]], thresholds: Sequence[float], path: str | Path) -> None:
    """Best MSE per GA generation through the whole protocol (evolve, prune, refine)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for joint, rows in histories.items():
        best = np.array([float(r["best_mse"]) for r in rows])
        ax.semilogy(np.arange(1, len(best) + 1), best, color=JOINT_COLOURS.get(joint, None), label=joint)
        parts = [r["part"] for r in rows]
        for k in range(1, len(parts)):
            if parts[k] != parts[k - 1]:
                ax.axvline(k + 0.5, color=JOINT_COLOURS.get(joint, "grey"), lw=0.5, ls=":")
    for th in thresholds:
        ax.axhline(th, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("GA generation (cumulative: evolve | prune | refine runs)")
    ax.set_ylabel("best MSE (deg²)")
    ax.legend()
    _save(fig, path)


def plot_combined(t: np.ndarray, angles: Mapping[str, np.ndarray], period_s: float, path: str | Path) -> None:
    """The combined two-leg controller: all four joints over several periods (20 ms samples)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, joint in zip(axes, ("hip", "knee")):
        for leg, style in (("left", "-"), ("right", "--")):
            ax.plot(t, angles[f"{leg}_{joint}_deg"], style, label=f"{leg} {joint}")
        for k in range(1, int(t[-1] / period_s) + 1):
            ax.axvline(k * period_s, color="grey", lw=0.5)
        ax.set_ylabel("angle (deg)")
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("combined controller: one network, both legs\n(right leg driven by the other half-centre neuron)")
    _save(fig, path)


def plot_statistics(rows: Sequence[Mapping], thesis_mse: Mapping[str, float], path: str | Path) -> None:
    """Distributions over seeds: final MSE (thesis protocol and refined) and surviving neurons."""
    joints = sorted({r["joint"] for r in rows})
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    for j, joint in enumerate(joints):
        sel = [r for r in rows if r["joint"] == joint]
        for k, (col, marker) in enumerate((("thesis_protocol_mse_deg2", "o"), ("final_mse_deg2", "s"))):
            y = [float(r[col]) for r in sel]
            x = np.full(len(y), 2 * j + k) + np.linspace(-0.15, 0.15, len(y))
            ax.scatter(x, y, marker=marker, color=JOINT_COLOURS.get(joint, "C0"))
        ax.hlines(thesis_mse[joint], 2 * j - 0.4, 2 * j + 1.4, color="k", ls="--", lw=0.8)
        counts = [(int(r["thesis_protocol_neurons"]), int(r["final_neurons"])) for r in sel]
        for k in range(2):
            values, n = np.unique([c[k] for c in counts], return_counts=True)
            bx.scatter(np.full(len(values), 2 * j + k), values, s=40 * n, color=JOINT_COLOURS.get(joint, "C0"))
    ax.set_xticks(range(2 * len(joints)), [f"{j}\n{p}" for j in joints for p in ("thesis protocol", "refined")])
    ax.set_yscale("log")
    ax.set_ylabel("MSE (deg²); dashed = thesis")
    bx.set_xticks(range(2 * len(joints)), [f"{j}\n{p}" for j in joints for p in ("thesis protocol", "refined")])
    bx.set_ylabel("surviving motor neurons (marker size = seeds)")
    ax.set_title(f"{len(rows) // max(1, len(joints))} seeds per joint")
    _save(fig, path)


def plot_joint_results(results: Mapping, targets: Mapping[str, Target], thesis_shares: Mapping,
                       histories: Mapping[str, Sequence[Mapping]], thresholds: Sequence[float],
                       paths: Sequence[str | Path]) -> None:
    """The four per-joint figures of the human section from `cpg.protocols.human.results.JointResult`s:
    survivors, spikes, trajectories, convergence (paths in that order)."""
    plot_survivors({j: r.shares for j, r in results.items()}, {j: r.signs for j, r in results.items()},
                   thesis_shares, paths[0])
    runs = {j: r.spike_run for j, r in results.items()}
    plot_spikes(runs, next(iter(runs.values()))[0].result.h, paths[1])
    plot_trajectories(targets, {j: r.curves for j, r in results.items()}, {j: r.mses for j, r in results.items()},
                      paths[2])
    plot_convergence(histories, thresholds, paths[3])
