"""cpg.sections.canonical: the Canonical section from the stage's JSON outputs.

The fixtures are a pipeline run's filter_design.json, networks_1p5hz.json and
application.json (canonical.source: thesis; tests/data/canonical/); the checks change one
measured number and expect the verdicts to follow it.
"""

import copy
import json
from pathlib import Path
from types import SimpleNamespace

import yaml

from cpg.sections.canonical import section_parts

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "canonical"
INP = SimpleNamespace(network_dir="nets", application_dir="app", filter_figure="filter.png",
                      application_figure="application.png", comparison_figure="comparison.png")


def inputs():
    load = lambda name: json.loads((DATA / name).read_text())  # noqa: E731
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    return load("filter_design.json"), load("networks_1p5hz.json"), load("application.json"), config


def misses(parts):
    return "".join(parts).count(">no<")


def test_section_names_every_network_and_frequency():
    filt, nets, app, config = inputs()
    html = "".join(section_parts(filt, nets, app, config, INP))
    for name in nets:
        assert f"nets/fig_{name}.png" in html and f"nets/wiring_{name}.png" in html
    for f in app["frequencies"]:
        assert f"app/walk_{f}hz.gif" in html
    assert "filter.png" in html and "comparison.png" in html


def test_a_ripple_in_the_adaptive_filter_is_a_miss():
    filt, nets, app, config = inputs()
    labels = list(filt["variants"])
    clean, rippling = copy.deepcopy(filt), copy.deepcopy(filt)
    clean["variants"][labels[1]]["servo_tick"]["extra_reversals_per_period"] = 0
    rippling["variants"][labels[1]]["servo_tick"]["extra_reversals_per_period"] = 2.0
    assert misses(section_parts(rippling, nets, app, config, INP)) == misses(section_parts(clean, nets, app, config, INP)) + 1


def test_a_knee_lag_far_from_90_degrees_is_a_miss():
    filt, nets, app, config = inputs()
    name = next(iter(nets))
    good, bad = copy.deepcopy(nets), copy.deepcopy(nets)
    good[name]["checks"]["left"]["knee_lag_deg"] = 90.0
    bad[name]["checks"]["left"]["knee_lag_deg"] = 150.0
    assert misses(section_parts(filt, bad, app, config, INP)) > misses(section_parts(filt, good, app, config, INP))
