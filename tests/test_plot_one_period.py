"""The one-period figure of plan, physics and robot: each run cut at its own left-hip crossing."""

from __future__ import annotations

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.plots.one_period import JOINTS, one_period, plot_one_period


def sine_run(period_s: float, delay_s: float, n: int = 400, tick_s: float = 0.02):
    t = np.arange(n) * tick_s
    phase = 2 * np.pi * (t - delay_s) / period_s
    return t, {j: (20 if "hip" in j else 10) * np.sin(phase + (np.pi if j.startswith("right") else 0.0))
               + (0 if "hip" in j else 160) for j in JOINTS}


def test_the_period_starts_at_the_first_upward_crossing_after_the_start():
    t, values = sine_run(0.7, 0.05)
    i0, i1 = one_period(t, values["left_hip"], start_s=2.0)
    # upward crossings at 0.05 + 0.7 k s: the first after 2 s is 2.15 s, the next 2.85 s (sampled every 20 ms)
    assert t[i0] == pytest.approx(2.16) and t[i1] == pytest.approx(2.86)


def test_runs_with_different_delays_and_periods_are_drawn_by_phase(tmp_path):
    periods = plot_one_period({"plan": sine_run(0.7, 0.0), "physics": sine_run(0.68, 0.3), "robot": sine_run(0.7, 0.04)},
                              tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 10_000
    for name, expected in (("plan", 0.7), ("physics", 0.68), ("robot", 0.7)):
        assert abs(periods[name] - expected) <= 0.02 + 1e-9  # one 20 ms sample


def test_a_run_without_a_whole_period_is_refused(tmp_path):
    t, values = sine_run(10.0, 0.0, n=100)
    with pytest.raises(UserError, match="fewer than two upward crossings"):
        plot_one_period({"plan": (t, values)}, tmp_path / "fig.png")
