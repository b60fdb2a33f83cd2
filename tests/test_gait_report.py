"""cpg.analysis.gait.knee_bumps and cpg.sections.gait on a hand-built cycle."""

import numpy as np
import pytest

from cpg.analysis.gait import cycle_extremum, knee_bumps
from cpg.gait import GaitCycle


def cycle_with_knee(knee):
    phase = np.arange(100) / 100
    hip = 20 * np.sin(2 * np.pi * phase)
    return GaitCycle(phase=phase, stride_s=1.1, angles={"left_hip_deg": hip, "left_knee_deg": knee,
                                                        "right_hip_deg": -hip, "right_knee_deg": knee[::-1]})


def test_double_bump_features_at_their_phases():
    phase = np.arange(100) / 100
    # straight knee with a 15 deg stance flexion at 15 % and a 60 deg swing flexion at 75 %
    knee = 178 - 15 * np.exp(-((phase - 0.15) / 0.05) ** 2) - 60 * np.exp(-((phase - 0.75) / 0.08) ** 2)
    b = knee_bumps(cycle_with_knee(knee), "left")
    assert b.stance_bump[1] == pytest.approx(15) and b.stance_bump[0] == pytest.approx(163, abs=0.1)
    assert b.swing_bump[1] == pytest.approx(75) and b.swing_bump[0] == pytest.approx(118, abs=0.1)
    assert 30 <= b.mid_stance[1] < 60 and b.double_bump
    flat = knee_bumps(cycle_with_knee(178 - 60 * np.exp(-((phase - 0.75) / 0.08) ** 2)), "left")
    assert not flat.double_bump  # no stance flexion: a single bump


def test_extremum_respects_the_phase_window():
    knee = np.arange(100, dtype=float)
    c = cycle_with_knee(knee)
    assert cycle_extremum(c, "left_knee_deg", np.argmax, 0.2, 0.5) == (49.0, 49.0)
    assert cycle_extremum(c, "left_knee_deg", np.argmin, 0.2, 0.5) == (20.0, 20.0)
