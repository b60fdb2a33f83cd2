"""Plan, physics and robot over one gait period, in one figure: what the mission compares.

The plan is the controller simulated on the host (its commands), the physics run the angles the
contact model's servos reached, the robot run the angles its potentiometers measured. Each source is
cut at its own upward zero crossing of the left hip after `start_s` and drawn against the phase of
that period, so runs that started at different times (or whose link lagged) line up by gait phase.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cpg.errors import UserError  # noqa: E402

JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
#: colour and line of each source, the same in every figure of the pair
STYLE = {"plan": dict(color="0.45", lw=2.5), "physics": dict(color="tab:brown", lw=1.5),
         "robot": dict(color="tab:red", lw=0, marker=".", ms=4)}


def one_period(t: np.ndarray, reference: np.ndarray, start_s: float) -> tuple[int, int]:
    """Sample indices [i0, i1) of the first whole period after `start_s`, from one upward zero
    crossing of `reference` (minus its mean) to the next."""
    x = np.asarray(reference, dtype=float) - np.mean(reference)
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0) & (np.asarray(t)[:-1] >= start_s)) + 1
    if len(up) < 2:
        raise UserError(f"one-period figure: fewer than two upward crossings of the left hip after {start_s:g} s")
    return int(up[0]), int(up[1])


def plot_one_period(runs: Mapping[str, tuple[np.ndarray, Mapping[str, np.ndarray]]], png: str | Path, *,
                    start_s: float = 2.0, title: str = "") -> dict[str, float]:
    """Draw each run's joint angles over its first whole period after `start_s`; returns each run's period (s).

    `runs` maps a source name ("plan", "physics", "robot") to (t_s, {joint: degrees})."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    periods = {}
    for name, (t, values) in runs.items():
        t = np.asarray(t, dtype=float)
        i0, i1 = one_period(t, values["left_hip"], start_s)
        periods[name] = float(t[i1] - t[i0])
        phase = (t[i0:i1 + 1] - t[i0]) / periods[name]
        for ax, joint in zip(axes.T.ravel(), JOINTS):
            ax.plot(phase, np.asarray(values[joint], dtype=float)[i0:i1 + 1],
                    label=f"{name} (period {periods[name]:.3f} s)", **STYLE.get(name, {}))
    for ax, joint in zip(axes.T.ravel(), JOINTS):
        ax.set_title(joint.replace("_", " "))
        ax.set_ylabel("deg")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("phase of the period (from the left hip's upward crossing)")
    axes[0, 0].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    Path(png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return periods
