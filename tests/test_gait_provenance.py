"""The converted gait files in data/gait agree with the untouched OpenSim sources in data/gait/raw.

The CSVs were converted by the data's curators; these checks re-derive them from the raw .mot
files with a separate reader, so the pipeline's input is traceable to the published data.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

GAIT = Path(__file__).resolve().parents[1] / "data" / "gait"
CONTACT_THRESHOLD_N = 20.0  # data/gait/README.md: foot contact = vertical force above 20 N


def read_mot(path: Path) -> pd.DataFrame:
    """An OpenSim .mot table: header lines up to 'endheader', then a tab-separated table with a column row."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 1
    names = lines[start].split()
    rows = [[float(x) for x in line.split()] for line in lines[start + 1:] if line.strip()]
    return pd.DataFrame(rows, columns=names)


@pytest.fixture(scope="module")
def series():
    return pd.read_csv(GAIT / "subject01_walk1_timeseries.csv")


@pytest.fixture(scope="module")
def grf():
    return read_mot(GAIT / "raw" / "subject01_walk1_grf.mot")


def test_angles_are_the_inverse_kinematics_solution(series):
    ik = read_mot(GAIT / "raw" / "subject01_walk1_ik.mot")
    assert len(ik) == len(series) == 211
    np.testing.assert_allclose(series["time_s"], ik["time"], atol=5e-6)
    for side in "rl":
        np.testing.assert_allclose(series[f"hip_flexion_{side}_deg"], ik[f"hip_flexion_{side}"], atol=5e-5)
        # the source's knee_angle is negative when flexed
        np.testing.assert_allclose(series[f"knee_flexion_{side}_deg"], -ik[f"knee_angle_{side}"], atol=5e-5)
        np.testing.assert_allclose(series[f"ankle_dorsiflexion_{side}_deg"], ik[f"ankle_angle_{side}"], atol=5e-5)
        np.testing.assert_allclose(series[f"thigh_from_vertical_{side}_deg"],
                                   ik[f"hip_flexion_{side}"] + ik["pelvis_tilt"], atol=2e-4)
    np.testing.assert_allclose(series["pelvis_tilt_deg"], ik["pelvis_tilt"], atol=5e-5)


def crossings(t: np.ndarray, f: np.ndarray, rising: bool) -> np.ndarray:
    """Times where f crosses the contact threshold (linear interpolation between samples)."""
    above = f > CONTACT_THRESHOLD_N
    idx = np.flatnonzero(above[1:] & ~above[:-1]) if rising else np.flatnonzero(~above[1:] & above[:-1])
    return t[idx] + (CONTACT_THRESHOLD_N - f[idx]) * (t[idx + 1] - t[idx]) / (f[idx + 1] - f[idx])


def test_events_are_the_vertical_force_threshold_crossings(grf, series):
    events = pd.read_csv(GAIT / "subject01_walk1_events.csv")
    t = grf["time"].to_numpy()
    window = (series["time_s"].min(), series["time_s"].max())
    for leg, column in (("right", "ground_force_vy"), ("left", "l_ground_force_vy")):
        f = grf[column].to_numpy()
        for kind, rising in (("foot_strike", True), ("foot_off", False)):
            expected = crossings(t, f, rising)
            expected = expected[(expected >= window[0]) & (expected <= window[1])]
            listed = events.query("leg == @leg and event == @kind")["time_s"].to_numpy()
            assert len(listed) == len(expected) > 0, (leg, kind)
            np.testing.assert_allclose(listed, expected, atol=1e-4)


def test_contact_flags_follow_the_vertical_force(grf, series):
    t = grf["time"].to_numpy()
    for leg, column in (("right", "ground_force_vy"), ("left", "l_ground_force_vy")):
        force = np.interp(series["time_s"], t, grf[column])
        flags = series[f"{leg}_foot_contact"].to_numpy()
        clear = np.abs(force - CONTACT_THRESHOLD_N) > 5.0  # samples right at the threshold may go either way
        np.testing.assert_array_equal(flags[clear], (force > CONTACT_THRESHOLD_N)[clear].astype(int))
