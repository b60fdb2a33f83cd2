"""One pattern for stages (issue 25 item 5, docs/architecture.md "Naming rule"): a workflow script is thin
(at most about 40 lines), and every module of `cpg.sections` has the one entry point its section script calls."""

from __future__ import annotations

import inspect
import pkgutil
from importlib import import_module
from pathlib import Path

import cpg.sections

ROOT = Path(__file__).resolve().parents[1]
#: "at most about 40 lines" (docs/architecture.md): 40 and a few lines of slack for a wrapped call
MAX_LINES = 45
#: the scripts that still compute in the workflow (docs/architecture.md, "Where the code does not yet follow
#: these rules"): the physics and hardware rules', changed by their own stages' work when issue 25 thinned the rest
NOT_YET_THIN = {"hardware_section.py"}


def test_every_workflow_script_is_thin():
    long = {p.name: n for p in sorted((ROOT / "workflow" / "scripts").glob("*.py"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES and p.name not in NOT_YET_THIN}
    assert long == {}, f"scripts over {MAX_LINES} lines (move the logic into the library): {long}"


def test_every_section_module_has_write_with_the_scripts_signature():
    names = [m.name for m in pkgutil.iter_modules(cpg.sections.__path__)]
    assert {"stage1_frequency", "stage2_phase", "half_centre", "canonical", "human", "gait", "controller", "firmware", "physics"} <= set(names)
    for name in names:
        write = import_module(f"cpg.sections.{name}").write
        assert list(inspect.signature(write).parameters) == ["inp", "out", "config", "log"], name
