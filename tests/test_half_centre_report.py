"""cpg.sections.half_centre: the half-centre section from the stage's outputs (runs.json, nsga2.json).

The fixtures are a pipeline run's runs.json and nsga2.json (tests/data/half_centre/); the
checks change one measured number and expect exactly that comparison to flip.
"""

import copy
import json
from pathlib import Path
from types import SimpleNamespace

import yaml

from cpg.sections.half_centre import close, section_parts

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "half_centre"
FIGS = SimpleNamespace(**{n: f"{n}.png" for n in ("fig_rk4", "fig_single", "fig_ifa", "fig_ifa2", "fig_frequency",
                                                   "fig_counts", "fig_convergence", "fig_1p5hz")})


def inputs():
    runs = json.loads((DATA / "runs.json").read_text())
    search = json.loads((DATA / "nsga2.json").read_text())
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["half_centre"]
    return runs, search, cfg


def misses(parts):
    return "".join(parts).count(">no<")


def test_section_lists_every_figure_and_the_thesis_comparison():
    runs, search, cfg = inputs()
    html = "".join(section_parts(runs, search, cfg, FIGS))
    for name in vars(FIGS):
        assert f"{name}.png" in html
    assert "RK4, dx/dt = x" in html and "Best solution of each repeat" in html


def test_one_wrong_number_flips_one_verdict():
    runs, search, cfg = inputs()
    before = misses(section_parts(runs, search, cfg, FIGS))
    bad = copy.deepcopy(runs)
    bad["rk4"]["max_rel_error"] = 1e-3  # RK4 no longer reproduces e
    assert misses(section_parts(bad, search, cfg, FIGS)) == before + 1
    key = f"IFA/{runs['integrators'][0]}"
    exact, off = copy.deepcopy(runs), copy.deepcopy(runs)
    exact["table04"][key]["steady_hz"] = runs["thesis_ifa"]["steady_hz"]
    off["table04"][key]["steady_hz"] = 1.1 * runs["thesis_ifa"]["steady_hz"]  # 10 % off the thesis
    assert misses(section_parts(off, search, cfg, FIGS)) == misses(section_parts(exact, search, cfg, FIGS)) + 1


def test_close_is_relative_to_the_thesis_value():
    assert close(1.019, 1.0) == "yes" and close(1.021, 1.0) == "no" and close(-1.05, -1.0, rel=0.1) == "yes"
