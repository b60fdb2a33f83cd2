"""Figure of the ingested human gait cycle (the stand-in for the thesis' Figure 12)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..gait import JOINTS, LEGS, GaitIngest  # noqa: E402
from .save import save_figure  # noqa: E402

COLOURS = {"left": "tab:blue", "right": "tab:red"}


def plot_cycle(ingest: GaitIngest, path: str | Path, reference_leg: str) -> None:
    """Hip and knee of both legs over one cycle: the closed mean (bold) and each stride (thin)."""
    cycle = ingest.cycle
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    grid = np.linspace(0.0, 100.0, ingest.strides["left_hip_deg"].shape[1])
    pct = np.append(cycle.phase, 1.0) * 100.0
    for ax, joint in zip(axes, JOINTS):
        for leg in LEGS:
            col = f"{leg}_{joint}_deg"
            for stride in ingest.strides[col]:
                ax.plot(grid, stride, color=COLOURS[leg], lw=0.7, alpha=0.35)
            y = cycle.angles[col]
            ax.plot(pct, np.append(y, y[0]), color=COLOURS[leg], lw=2, label=f"{leg} (closed mean)")
        ax.set_ylabel(f"{joint} angle (deg)")
        ax.grid(alpha=0.3)
    axes[0].set_title(
        f"One gait cycle: {reference_leg} foot strike to the next ({cycle.stride_s:.3f} s); thin: single strides",
        fontsize=10,
    )
    axes[0].legend(loc="upper left", fontsize=8)
    axes[1].set_xlabel("gait cycle (%)")
    axes[1].annotate("180 deg = straight knee", xy=(0.99, 0.97), xycoords="axes fraction", ha="right", va="top", fontsize=8)
    save_figure(fig, path, dpi=110, tight_layout=True)
