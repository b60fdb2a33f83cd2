"""cpg.physics.validation_runs.push_summary on hand-built disturbance results (the figures worked out by hand)."""

from __future__ import annotations

from cpg.physics.validation_runs import push_summary


def _rows(fell_nominal, pushes, slopes=()):
    rows = [{"kind": "nominal", "value": 0.0, "survived": fell_nominal is None, "fell_at_s": fell_nominal}]
    rows += [{"kind": "push", "value": v, "survived": s, "fell_at_s": None if s else 3.0} for v, s in pushes]
    rows += [{"kind": "slope", "value": v, "survived": s, "fell_at_s": None if s else 2.0} for v, s in slopes]
    return rows


def test_the_human_controllers_pushes_are_summarised():
    human = {"gait": "human_combined", "pitch": "free", "ladder": {"x": 1},
             "rows": _rows(None, [(0.5, True), (-0.5, False), (2.0, False), (-2.0, False)], [(5.0, True)])}
    other = {"gait": "canonical_1hz", "pitch": "free", "rows": _rows(1.2, [(0.5, False)])}
    d = {("human_combined", "free"): human, ("canonical_1hz", "free"): other}
    s = push_summary(d, "free")
    # smallest impulse 0.5 N s: one of its two pushes survived; 1 of 4 pushes in all; 2 of 5 disturbed scenarios
    assert (s["gait"], s["nominal_fell"], s["smallest_n_s"]) == ("human_combined", False, 0.5)
    assert (s["smallest_survival_pct"], s["survival_pct"], s["all_scenarios_survival_pct"]) == (50.0, 25.0, 40.0)
    assert s["ladders"] == {"human_combined": {"x": 1}}  # only gaits that carry a ladder


def test_without_the_human_controller_the_first_gait_of_the_reading_stands_in():
    d = {("canonical_2hz", "locked"): {"gait": "canonical_2hz", "pitch": "locked", "rows": _rows(4.0, [(1.0, True)])},
         ("canonical_1hz", "locked"): {"gait": "canonical_1hz", "pitch": "locked", "rows": _rows(None, [(1.0, False)])}}
    s = push_summary(d, "locked")
    assert s["gait"] == "canonical_1hz" and s["survival_pct"] == 0.0  # sorted: canonical_1hz before canonical_2hz
    assert push_summary(d, "free") is None  # no disturbance runs in that reading
