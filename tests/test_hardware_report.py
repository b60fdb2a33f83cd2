"""The hardware section's rows (cpg.protocols.hardware_report) on constructed comparisons and a
constructed calibration: the update period from the sample rate, the worst joint after calibration."""

from types import SimpleNamespace

import pytest

from cpg.protocols import hardware_report as hw


def test_the_update_period_is_the_inverse_of_the_cpg_modes_sample_rate():
    rows = hw.comparison_rows({"rate_hz": 25.0, "samples": 99, "expected": 100, "overruns": 0}, None)
    assert len(rows) == 1 and rows[0]["ours"] == pytest.approx(40.0) and rows[0]["thesis"] == 40
    assert rows[0]["note"] == "99 of 100 ticks reported, 0 firmware overruns"
    assert hw.comparison_rows(None, None) == []


def test_calibration_rows_take_the_worst_joint_after_and_say_when_there_is_none():
    cal = {"joints": {"left_knee": {"gain": 1.1, "offset_deg": -2.0}, "left_hip": {"gain": 1.0, "offset_deg": 0.0}},
           "error_before_deg": {"left_knee": 20.0, "left_hip": 0.5}, "error_after_deg": {"left_knee": 0.7, "left_hip": 0.2}}
    (row,) = hw.comparison_rows(None, cal)
    assert row["ours"] == 0.7 and row["match"] == "yes" and row["thesis"] == 20
    (row,) = hw.comparison_rows(None, {**cal, "error_after_deg": None})
    assert row["ours"] is None and row["match"] == "no"
    text, table = hw.calibration_parts(cal, {"left_knee": {"gain": 1.1667}})
    assert "left_knee: gain 1.1667, offset 0.0 deg" in text
    assert "none" in hw.calibration_parts(cal, {})[0]
    assert "Calibration sweep" in table and "1.1" in table


def test_joint_and_link_rows_carry_the_comparisons_numbers():
    joint = SimpleNamespace(rms_deg=1.0, max_deg=2.0, lag_ms=60.0, rms_after_lag_deg=0.5, commanded_max_deg=0.0)
    c = SimpleNamespace(joints={"left_hip": joint, "left_knee": joint}, samples=10, expected=12, lost=2, gaps=1,
                        late=0, rate_hz=50.0, firmware_late_us_mean=12.4, firmware_late_us_max=99.6,
                        arrival_jitter_ms=0.3, overruns=0)
    rows = hw.joint_rows("table", c)
    assert [r["joint"] for r in rows] == ["left_hip", "left_knee"] and rows[0]["lag (ms)"] == 60.0
    link = hw.link_row("table", c)
    assert link["firmware tick lateness mean / max (us)"] == "12 / 100" and link["lost"] == 2
