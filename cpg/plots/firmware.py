"""Figure of the firmware stage: the C core's joint commands over the Python backend's."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def c_vs_python(angles: pd.DataFrame, path: str | Path) -> None:
    """One panel per joint: Python float64 and C fixed point (columns <joint>_python_deg and
    <joint>_c_fixed_deg of `cpg.firmware.checks.check_controller`'s table), difference on the right."""
    cols = [c for c in angles.columns if c.endswith("_python_deg")]
    fig, axes = plt.subplots(len(cols), 1, figsize=(8, 1.8 * len(cols)), sharex=True, squeeze=False)
    for ax, col in zip(axes[:, 0], cols):
        ax.plot(angles.time_s, angles[col], label="Python float64", lw=2, color="0.7")
        cfix = col.replace("_python_deg", "_c_fixed_deg")
        if cfix in angles:
            ax.plot(angles.time_s, angles[cfix], label="C fixed point", lw=0.8, color="C3")
            diff = ax.twinx()
            diff.plot(angles.time_s, angles[cfix] - angles[col], lw=0.5, color="C0")
            diff.set_ylabel("C - Python (deg)", fontsize=7, color="C0")
        ax.set_ylabel(col.replace("_python_deg", "").replace("_", " ") + " (deg)")
    axes[0, 0].legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
