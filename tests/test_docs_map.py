"""The newcomer's map cannot go stale: the committed stage diagram (docs/stages.dot, rendered to
docs/stages.svg and shown in docs/architecture.md) holds exactly the workflow's rules and
dependencies as `snakemake --rulegraph` gives them now, and the SVG was rendered from that dot.
Regenerate both with `.venv/bin/python tools/stage_diagram.py`."""

from __future__ import annotations

import importlib.util
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("stage_diagram", ROOT / "tools" / "stage_diagram.py")
stage_diagram = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(stage_diagram)

_DOT_NODE = re.compile(r'^\s*"(\w+)";\s*$', re.MULTILINE)
_DOT_EDGE = re.compile(r'^\s*"(\w+)" -> "(\w+)";\s*$', re.MULTILINE)
_SVG = "{http://www.w3.org/2000/svg}"


def _committed_dot() -> tuple[set[str], set[tuple[str, str]]]:
    text = stage_diagram.DOT_FILE.read_text()
    return set(_DOT_NODE.findall(text)), set(_DOT_EDGE.findall(text))


@pytest.fixture(scope="module")
def workflow_graph():
    return stage_diagram.parse_rulegraph(stage_diagram.rulegraph_text())


def test_committed_diagram_has_the_workflows_rules_and_edges(workflow_graph):
    rules, edges = workflow_graph
    dot_rules, dot_edges = _committed_dot()
    hint = "docs/stages.dot is stale: run .venv/bin/python tools/stage_diagram.py"
    assert dot_rules == rules, hint
    assert dot_edges == edges, hint
    # the rulegraph itself is not empty or trivial: every stage of the README is in it
    assert {"gait_ingest", "stage1_frequency_sweep", "human_controller", "report"} <= rules
    assert ("stage1_frequency_sweep", "stage2_phase_sweep") in edges


def test_committed_diagram_is_the_generators_output(workflow_graph):
    rules, edges = workflow_graph
    assert stage_diagram.DOT_FILE.read_text() == stage_diagram.stage_dot(
        rules, edges, stage_diagram.rule_files())


def test_svg_renders_the_committed_dot():
    dot_rules, dot_edges = _committed_dot()
    root = ET.parse(stage_diagram.SVG_FILE).getroot()
    titles = {cls: set() for cls in ("node", "edge")}
    for group in root.iter(f"{_SVG}g"):
        if group.get("class") in titles:
            titles[group.get("class")].add(group.find(f"{_SVG}title").text)
    assert titles["node"] == dot_rules
    assert titles["edge"] == {f"{a}->{b}" for a, b in dot_edges}


def test_parse_rulegraph_drops_the_collector_and_names_edges():
    text = """digraph snakemake_dag {
	0[label = "all", color = "0.00 0.6 0.85", style="rounded"];
	1[label = "a", color = "0.17 0.6 0.85", style="rounded"];
	2[label = "b", color = "0.19 0.6 0.85", style="rounded"];
	1 -> 2
	2 -> 0
	1 -> 0
}"""
    assert stage_diagram.parse_rulegraph(text) == ({"a", "b"}, {("a", "b")})


def test_every_rule_off_the_diagram_is_named_in_the_architecture_doc(workflow_graph):
    rules, _ = workflow_graph
    defined = set(stage_diagram.rule_files())
    doc = (ROOT / "docs" / "architecture.md").read_text()
    assert "stages.svg" in doc
    for rule in sorted(defined - rules):
        assert f"`{rule}`" in doc, f"rule {rule} is neither in the diagram nor in docs/architecture.md"
