"""Figures of the closed-loop stage (issue 22): the GA's fitness history, the phase-response curve, the speed change."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def plot_history(generations: Sequence[Mapping[str, Any]], title: str, path) -> None:
    """Per generation, on that generation's scenario sample: the best and median member's score and the open loop's."""
    g = [r["generation"] for r in generations]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    ax[0].plot(g, [r["best_score"] for r in generations], "o-", label="best member")
    ax[0].plot(g, [r["median_score"] for r in generations], "s--", label="median member")
    ax[0].plot(g, [r["open_loop_score"] for r in generations], "k:", marker="x", label="open loop (same sample)")
    ax[0].set(xlabel="generation", ylabel="standing fraction x distance (m)", title=title)
    ax[0].legend(fontsize=8)
    ax[1].plot(g, [r["best_standing_fraction"] for r in generations], "o-", label="best member")
    ax[1].plot(g, [r["open_loop_standing_fraction"] for r in generations], "k:", marker="x", label="open loop")
    ax[1].set(xlabel="generation", ylabel="fraction of the run standing", ylim=(-0.05, 1.05))
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def plot_prc(curves: Mapping[str, Sequence[Mapping[str, Any]]], title: str, path) -> None:
    """Phase shift (periods, + = advanced) against the phase of the perturbation, one line per controller; a fall is
    marked at 0 with a cross."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for label, rows in curves.items():
        x = np.array([r["phase"] for r in rows])
        y = np.array([r["phase_shift_periods"] for r in rows], dtype=float)
        line, = ax.plot(x, y, "o-", label=label)
        fell = np.array([r["fell"] for r in rows])
        if fell.any():
            ax.plot(x[fell], np.zeros(fell.sum()), "x", color=line.get_color(), ms=9)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set(xlabel="phase of the push (fraction of the period)", ylabel="phase shift (periods)", title=title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def plot_drive(mapping: Sequence[Mapping[str, float]], run: Mapping[str, Any], path, reference: Mapping[str, Any] | None = None) -> None:
    """Left: the network's frequency against the drive (no physics). Right: the stride frequency of the closed-loop run
    while the drive steps through its targets (and of `reference`, the zero-feedback controller's run, if given)."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    ax[0].plot([m["drive"] for m in mapping], [m["frequency_hz"] for m in mapping], "o-")
    ax[0].set(xlabel="drive level (current into the half-centre)", ylabel="network frequency (Hz)", title="drive -> frequency")
    ax[1].plot(run["stride_end_s"], run["stride_hz"], "o-", ms=3, label="closed loop")
    if reference:
        ax[1].plot(reference["stride_end_s"], reference["stride_hz"], "s--", ms=3, label="zero feedback (open loop + drive)")
    seg = run["segment_s"]
    for k, s in enumerate(run["segments"]):
        ax[1].hlines(s["target_hz"], k * seg, (k + 1) * seg, colors="k", linestyles=":", label="target" if k == 0 else None)
    if run.get("fell_at_s") is not None:
        ax[1].axvline(run["fell_at_s"], color="r", label="fell")
    ax[1].set(xlabel="time (s)", ylabel="Hz", title="speed change in one run")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
