"""The layer rule of docs/architecture.md: imports only point down, checked by import-linter.

The contract is `[tool.importlinter]` in pyproject.toml; `lint-imports` reads every import of
cpg/ (lazy ones inside functions too). A module loaded by a name in a string is invisible to
it, so the last test refuses those.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
#: the layers of the contract, as pyproject.toml spells the engines' three rows
ENGINE_ROWS = '    "physics | firmware | readout",\n    "search",\n    "sim",\n'


def _lint(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(LINT_IMPORTS), "--no-cache", "--no-logo", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


def test_imports_only_point_down():
    result = _lint()
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 kept, 0 broken" in result.stdout


def test_the_contract_breaks_when_two_layers_are_swapped(tmp_path):
    """Constructed: with sim placed above readout, readout's real imports of sim must be reported."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert ENGINE_ROWS in text, "the engines' rows of the contract changed: update ENGINE_ROWS"
    swapped = text.replace(ENGINE_ROWS, '    "sim",\n    "search",\n    "physics | firmware | readout",\n')
    config = tmp_path / "pyproject.toml"
    config.write_text(swapped, encoding="utf-8")
    result = _lint(str(config))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "cpg.readout is not allowed to import cpg.sim" in result.stdout
    assert "cpg.readout.filter -> cpg.sim.equations" in result.stdout


#: the one module that loads modules by name: the CLI discovers its sub-commands in cpg.commands,
#: the layer right below it
LOADS_BY_NAME = {"cpg/cli.py"}


def test_no_module_is_loaded_by_a_name_in_a_string():
    found = []
    for path in sorted((ROOT / "cpg").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), rel)):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name not in ("import_module", "__import__"):
                continue
            arg = node.args[0] if node.args else None
            stdlib = isinstance(arg, ast.Constant) and isinstance(arg.value, str) and not arg.value.startswith("cpg")
            if not stdlib and rel not in LOADS_BY_NAME:
                found.append(f"{rel}:{node.lineno}")
    assert not found, f"modules loaded by name, invisible to the layer contract: {found}"
