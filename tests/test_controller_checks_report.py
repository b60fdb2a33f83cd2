"""The controller checks' section (cpg.sections.controller) on constructed checks:
its rows carry the checks' numbers, the divergence in seconds and the worst cases across controllers."""

import re

from cpg.sections import controller as report

CFG = {"servo_tick_s": 0.02, "precision_check_s": 10.0, "startup_check_s": 10.0, "warm_start_periods": 3,
       "joint_limits_deg": {"hip": [-45, 45], "knee": [100, 180]}}


def checks(max_err, divergence, outside, deviation):
    return {
        "neurons": 6, "startup_policy": "warm",
        "precision_float32": {"reference_spikes": 100, "exact": 0.98, "within_1": 1.0, "within_2": 1.0,
                              "first_divergence_step": divergence, "max_angle_error_deg": max_err,
                              "rms_angle_error_deg": max_err / 2, "frequency_error": 0.0},
        "startup": {"warm_clamped": {"hip": 0, "knee": 1}, "cold_clamped": {"hip": 2, "knee": 3},
                    "cold_outside_range": {"hip": 4, "knee": 5}, "warm_max_clip_deg": 0.5,
                    "cold_max_clip_deg": 9.0, "cold_settling_s": 1.5},
        "tables": {"a.csv": {"rows": 10, "outside_limits": outside, "max_deviation_deg": deviation},
                   "b.csv": {"rows": 5, "outside_limits": 0, "max_deviation_deg": 0.0}},
    }


def test_rows_carry_the_checks_and_the_divergence_in_seconds():
    c = checks(0.25, 150, 0, 0.0)
    assert report.precision_row("x.yaml", c, 0.002)["first divergence (s)"] == 150 * 0.002
    assert report.precision_row("x.yaml", checks(0.25, None, 0, 0.0), 0.002)["first divergence (s)"] is None
    s = report.startup_row("x.yaml", c)
    assert (s["clamped, file's start-up"], s["clamped, cold start"], s["outside range, cold start"]) == (1, 5, 9)
    assert [r["table"] for r in report.table_rows("x.yaml", c)] == ["a.csv", "b.csv"]


def test_the_comparison_gives_the_worst_controller_and_the_total_outside_the_limits():
    parts = report.section_parts({"one.yaml": checks(0.25, 10, 2, 0.0), "two.yaml": checks(0.75, None, 3, 0.125)},
                                 {"one.yaml": 0.002, "two.yaml": 0.002}, CFG)
    assert len(parts) == 6
    comparison = re.sub(r"<[^>]+>", " ", parts[0])
    assert "0.75" in comparison and "0.125" in comparison and re.search(r"\b5\b", comparison)
    assert "one.yaml" in parts[2] and "two.yaml" in parts[2] and "20 ms" in parts[1]
