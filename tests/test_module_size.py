"""No module of cpg over about 400 lines without the reason in its docstring (issue 25, "Done when")."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 420  # "about 400"
#: the phrase a long module's docstring states its reason under
REASON = "Why one module"
#: long modules whose reason is not written yet (docs/architecture.md, "Where the code does not yet follow these rules")
NOT_YET = {"cpg/record/writer.py", "cpg/hardware/virtual.py", "cpg/protocols/closed_loop.py", "cpg/hardware/compare.py"}


def test_every_long_module_says_why_it_is_one_module():
    missing = {}
    for path in sorted((ROOT / "cpg").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text(encoding="utf-8")
        n = len(text.splitlines())
        if n > MAX_LINES and rel not in NOT_YET and REASON not in (ast.get_docstring(ast.parse(text)) or ""):
            missing[rel] = n
    assert missing == {}, f"modules over {MAX_LINES} lines: split them or say why in the docstring ('{REASON} ...'): {missing}"
