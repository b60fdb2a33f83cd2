from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.robot import load_geometry, pose

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")


def test_geometry_file_in_si_units():
    assert GEO.thigh_m == pytest.approx(0.1) and GEO.shin_m == pytest.approx(0.1)
    assert GEO.hip_mass_kg == pytest.approx(0.1) and GEO.shin_mass_kg == pytest.approx(0.031)


def random_angles(n=500, seed=3):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-10, 35, n), rng.uniform(120, 180, n), rng.uniform(-10, 35, n), rng.uniform(120, 180, n))


def test_segment_lengths_are_preserved():
    p = pose(*random_angles(), GEO)
    for leg in (p.left, p.right):
        np.testing.assert_allclose(np.linalg.norm(leg.knee - leg.hip, axis=1), GEO.thigh_m)
        np.testing.assert_allclose(np.linalg.norm(leg.foot - leg.knee, axis=1), GEO.shin_m)
        np.testing.assert_allclose(np.linalg.norm(leg.thigh_mass - leg.hip, axis=1), GEO.thigh_mass_offset_m)
        np.testing.assert_allclose(np.linalg.norm(leg.shin_mass - leg.knee, axis=1), GEO.shin_mass_offset_m)


def test_stance_foot_on_the_ground_and_swing_foot_above_it():
    p = pose(*random_angles(), GEO)
    stance = np.where(p.left_stance, p.left.foot[:, 1], p.right.foot[:, 1])
    swing = np.where(p.left_stance, p.right.foot[:, 1], p.left.foot[:, 1])
    np.testing.assert_allclose(stance, 0.0, atol=1e-15)
    assert np.all(swing >= -1e-15)
    np.testing.assert_array_equal(p.left.hip[:, 0], 0.0)  # treadmill view: hips only move vertically


def test_conventions_straight_leg_hangs_under_the_hip():
    p = pose([0.0], [180.0], [0.0], [180.0], GEO)
    assert p.hip_height[0] == pytest.approx(0.2)
    np.testing.assert_allclose(p.left.foot[0], [0.0, 0.0], atol=1e-15)


def test_conventions_hip_positive_is_forward_and_knee_bends_backwards():
    p = pose([30.0], [180.0], [0.0], [90.0], GEO)
    # left thigh 30 deg forward: knee ahead of the hip
    assert p.left.knee[0, 0] == pytest.approx(0.1 * np.sin(np.radians(30)))
    # right knee at 90 deg with the thigh vertical: shin points straight back
    np.testing.assert_allclose(p.right.foot[0] - p.right.knee[0], [-0.1, 0.0], atol=1e-15)
    # the straight left leg is the longer one, so it stands
    assert p.left_stance[0]


def test_bad_series_are_rejected():
    with pytest.raises(UserError, match="equally long"):
        pose([0, 1], [180], [0], [180])
    with pytest.raises(UserError, match="NaN"):
        pose([np.nan], [180], [0], [180])
