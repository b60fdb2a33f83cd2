"""docs/model.md is the project's statement of the model: every reference to one of its sections resolves."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "docs" / "model.md"
SEARCHED = ("cpg", "docs", "workflow", "tests", "config", "benchmarks", "reports")
REFERENCE = re.compile(r"docs/model\.md#([A-Za-z0-9_-]+)")


def anchors(markdown: str) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens."""
    out = set()
    for line in markdown.splitlines():
        m = re.match(r"#{1,6} (.+)", line)
        if m:
            out.add(re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-"))
    return out


def test_anchor_rule_on_headings_of_known_form():
    assert anchors("## The neuron\n### Stage 1: OSCILLATIONS\n## Human-like controller\n") == {
        "the-neuron", "stage-1-oscillations", "human-like-controller"}


def test_every_reference_to_a_section_of_the_model_document_resolves():
    known = anchors(MODEL.read_text(encoding="utf-8"))
    refs = []
    for top in SEARCHED:
        for path in (ROOT / top).rglob("*"):
            if path.suffix not in {".py", ".md", ".smk", ".yaml", ".rst", ".txt"} or "__pycache__" in path.parts:
                continue
            for anchor in REFERENCE.findall(path.read_text(encoding="utf-8", errors="replace")):
                refs.append((path.relative_to(ROOT), anchor))
    for name in ("Snakefile",):
        refs += [(Path(name), a) for a in REFERENCE.findall((ROOT / name).read_text(encoding="utf-8"))]
    assert refs, "the code refers to the model document's sections (cpg/sim/equations.py does)"
    broken = [(str(p), a) for p, a in refs if a not in known]
    assert not broken, f"references to sections docs/model.md does not have: {broken[:10]}"


def test_no_reference_to_a_document_the_repository_does_not_hold():
    """The code once cited "SPEC section N" of a restatement that is not in the repository."""
    spec = re.compile(r"\bSPEC(?: sections?)? ?\d")
    found = []
    for top in SEARCHED:
        for path in (ROOT / top).rglob("*"):
            if path.suffix not in {".py", ".md", ".smk", ".yaml", ".rst", ".txt"} or "__pycache__" in path.parts:
                continue
            found += [f"{path.relative_to(ROOT)}: {m.group(0)}"
                      for m in spec.finditer(path.read_text(encoding="utf-8", errors="replace"))]
    assert not found, f"references to SPEC, which the repository does not hold: {found[:10]}"
