"""Gait ingest: malformed input, conventions, closing and resampling of the cycle."""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.io.tables import read_numeric_csv
from cpg.gait import (
    CYCLE_COLUMNS, close_cycle, ingest_gait, read_cycle, sample_cycle, write_cycle,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "gait"
COLUMNS = ["time_s", "hip_flexion_r_deg", "knee_flexion_r_deg", "hip_flexion_l_deg", "knee_flexion_l_deg"]
STRIDE = 1.0  # s, synthetic strides
STRIKES = (0.25, 1.25, 2.25)  # left foot strikes of the synthetic walk


def hip(t):
    """Synthetic left hip flexion: one sine per stride, zero at the foot strikes."""
    return 20.0 * np.sin(2 * np.pi * (t - STRIKES[0]) / STRIDE)


def knee_flexion(t):
    return 30.0 * (1.0 - np.cos(2 * np.pi * (t - STRIKES[0]) / STRIDE))


def write_walk(path, t=None, overrides=None, columns=COLUMNS):
    """A 60 Hz synthetic walk; the right leg is the left one half a stride later."""
    t = np.arange(0.0, 2.5, 1 / 60) if t is None else t
    values = {
        "time_s": t,
        "hip_flexion_l_deg": hip(t), "knee_flexion_l_deg": knee_flexion(t),
        "hip_flexion_r_deg": hip(t - STRIDE / 2), "knee_flexion_r_deg": knee_flexion(t - STRIDE / 2),
    }
    rows = [[f"{values[c][k]:.10f}" for c in columns] for k in range(len(t))]
    for (row, col), text in (overrides or {}).items():
        rows[row][columns.index(col)] = text
    path.write_text("\n".join([",".join(columns)] + [",".join(r) for r in rows]) + "\n")
    return path


def write_events(path, strikes=STRIKES):
    lines = ["time_s,leg,event"] + [f"{t},left,foot_strike" for t in strikes]
    lines += [f"{t + STRIDE / 2},right,foot_strike" for t in strikes]
    lines.sort(key=lambda s: float(s.split(",")[0]) if s[0].isdigit() else -1)
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def events(tmp_path):
    return write_events(tmp_path / "events.csv")


def test_missing_column_is_named(tmp_path, events):
    series = write_walk(tmp_path / "walk.csv", columns=[c for c in COLUMNS if c != "knee_flexion_l_deg"])
    with pytest.raises(UserError, match=r"walk\.csv: missing column 'knee_flexion_l_deg'"):
        ingest_gait(series, events)


@pytest.mark.parametrize("text", ["abc", "", "nan", "inf"])
def test_non_numeric_value_names_file_row_and_column(tmp_path, events, text):
    series = write_walk(tmp_path / "walk.csv", overrides={(10, "hip_flexion_r_deg"): text})
    # data row 10 is line 12 of the file (the header is row 1)
    with pytest.raises(UserError, match=r"walk\.csv: row 12, column 'hip_flexion_r_deg': .* is not a finite number"):
        ingest_gait(series, events)


def test_non_monotonic_time_names_row_and_column(tmp_path, events):
    t = np.arange(0.0, 2.5, 1 / 60)
    t[30] = t[28]
    series = write_walk(tmp_path / "walk.csv", t=t)
    with pytest.raises(UserError, match=r"walk\.csv: row 32, column 'time_s': .* does not come after"):
        ingest_gait(series, events)


def test_fewer_samples_than_one_stride(tmp_path, events):
    series = write_walk(tmp_path / "walk.csv", t=np.arange(0.0, 1.2, 1 / 60))  # only one left strike inside
    with pytest.raises(UserError, match=r"walk\.csv: column 'time_s' \(rows 2-73, .*\) holds fewer samples than one full left stride"):
        ingest_gait(series, events)


def test_bad_event_leg_is_named(tmp_path):
    series = write_walk(tmp_path / "walk.csv")
    bad = tmp_path / "events.csv"
    bad.write_text("time_s,leg,event\n0.25,left,foot_strike\n0.75,middle,foot_strike\n")
    with pytest.raises(UserError, match=r"events\.csv: row 3, column 'leg': 'middle'"):
        ingest_gait(series, bad)


def test_conventions_and_resampling_of_a_known_walk(tmp_path, events):
    """Synthetic sines: the cycle must reproduce them, knee = 180 - flexion, right leg half a cycle later."""
    ing = ingest_gait(write_walk(tmp_path / "walk.csv"), events, reference_leg="left", samples_per_cycle=50)
    cyc = ing.cycle
    assert len(ing.stride_times_s) == 2 and cyc.stride_s == pytest.approx(STRIDE)
    phase = np.arange(50) / 50
    np.testing.assert_allclose(cyc.phase, phase)
    t = STRIKES[0] + phase * STRIDE
    np.testing.assert_allclose(cyc.column("left", "hip"), hip(t), atol=2e-3)
    np.testing.assert_allclose(cyc.column("left", "knee"), 180.0 - knee_flexion(t), atol=2e-3)
    np.testing.assert_allclose(cyc.column("right", "hip"), hip(t - STRIDE / 2), atol=2e-3)
    assert cyc.column("left", "knee")[0] == pytest.approx(180.0, abs=2e-3)  # straight at foot strike
    assert cyc.column("left", "hip")[12] > 0  # a quarter cycle after the strike: thigh forward


def test_close_cycle_removes_exactly_a_linear_drift():
    phase = np.linspace(0.0, 1.0, 41)
    periodic = 3.0 + np.sin(2 * np.pi * phase)
    closed = close_cycle(periodic + 0.7 * phase)
    np.testing.assert_allclose(closed, periodic, atol=1e-12)
    assert closed[-1] == pytest.approx(closed[0])


def test_ingested_cycle_closes_drifting_strides(tmp_path, events):
    """Strides that drift 2 deg per stride at the hip still give a cycle that ends where it starts."""
    series = tmp_path / "walk.csv"
    write_walk(series)
    t = np.arange(0.0, 2.5, 1 / 60)
    rows = series.read_text().splitlines()
    col = COLUMNS.index("hip_flexion_l_deg")
    for k, line in enumerate(rows[1:], start=1):
        cells = line.split(",")
        cells[col] = f"{float(cells[col]) + 2.0 * t[k - 1]:.10f}"
        rows[k] = ",".join(cells)
    series.write_text("\n".join(rows) + "\n")
    ing = ingest_gait(series, events, samples_per_cycle=64)
    assert ing.seam_drift_deg["left_hip_deg"] == pytest.approx(2.0, abs=1e-3)
    y = ing.cycle.column("left", "hip")
    # removing the drift leaves the undrifted sine (plus the strides' mean offset)
    phase = np.arange(64) / 64
    np.testing.assert_allclose(y - y[0], hip(STRIKES[0] + phase * STRIDE), atol=2e-3)
    # and the periodic interpolant is continuous in value and slope across the seam
    eps = 1e-3
    before = sample_cycle(ing.cycle, 1.0, 1, "left", "hip", start_phase=-eps)[1][0]
    after = sample_cycle(ing.cycle, 1.0, 1, "left", "hip", start_phase=eps)[1][0]
    assert (before + after) / 2 == pytest.approx(y[0], abs=1e-3)
    assert (after - before) / (2 * eps) == pytest.approx(2 * np.pi * 20.0, rel=5e-3)


def test_sample_cycle_time_scales_to_a_frequency(tmp_path, events):
    cyc = ingest_gait(write_walk(tmp_path / "walk.csv"), events, samples_per_cycle=40).cycle
    t, y = sample_cycle(cyc, 1.5, 67, "left", "hip")
    np.testing.assert_allclose(t, np.arange(67) / (67 * 1.5))
    np.testing.assert_allclose(y, 20.0 * np.sin(2 * np.pi * np.arange(67) / 67), atol=0.02)
    _, shifted = sample_cycle(cyc, 1.5, 67, "left", "hip", start_phase=0.5)
    np.testing.assert_allclose(shifted, -y, atol=0.03)
    with pytest.raises(UserError, match="frequency"):
        sample_cycle(cyc, 0.0, 10, "left", "hip")
    with pytest.raises(UserError, match="no gait column 'left_ankle_deg'"):
        sample_cycle(cyc, 1.0, 10, "left", "ankle")


def test_matches_the_data_sets_own_cycle_file():
    """Our stride averaging agrees with the cycle the data set ships (made independently, data/gait/README.md)."""
    ing = ingest_gait(DATA / "subject01_walk1_timeseries.csv", DATA / "subject01_walk1_events.csv",
                      reference_leg="left", samples_per_cycle=100)
    shipped = read_numeric_csv(DATA / "subject01_walk1_cycle_left.csv",
                               ["gait_cycle_pct", "hip_flexion_l_deg", "knee_flexion_l_deg", "hip_flexion_r_deg"],
                               time_column="gait_cycle_pct")
    mean = {c: s.mean(axis=0) for c, s in ing.strides.items()}
    # both are rounded to 4 decimals and splined from slightly different inputs: a few thousandths of a degree
    np.testing.assert_allclose(mean["left_hip_deg"], shipped["hip_flexion_l_deg"], atol=5e-3)
    np.testing.assert_allclose(mean["left_knee_deg"], 180.0 - shipped["knee_flexion_l_deg"], atol=5e-3)
    np.testing.assert_allclose(mean["right_hip_deg"], shipped["hip_flexion_r_deg"], atol=5e-3)


def test_cycle_file_round_trip(tmp_path, events):
    cyc = ingest_gait(write_walk(tmp_path / "walk.csv"), events, samples_per_cycle=30).cycle
    write_cycle(cyc, tmp_path / "cycle.csv")
    assert (tmp_path / "cycle.csv").read_text().splitlines()[0] == ",".join(CYCLE_COLUMNS)
    back = read_cycle(tmp_path / "cycle.csv")
    np.testing.assert_array_equal(back.phase, cyc.phase)
    assert back.stride_s == pytest.approx(cyc.stride_s, rel=1e-12)
    for c, y in cyc.angles.items():
        np.testing.assert_array_equal(back.angles[c], y)


def test_cycle_file_with_uneven_phase_is_refused(tmp_path, events):
    cyc = ingest_gait(write_walk(tmp_path / "walk.csv"), events, samples_per_cycle=10).cycle
    path = tmp_path / "cycle.csv"
    write_cycle(cyc, path)
    lines = path.read_text().splitlines()
    cells = lines[4].split(",")
    cells[0] = "0.33"
    lines[4] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match=r"cycle\.csv: row 5, column 'phase'"):
        read_cycle(path)
