"""The code lints clean with the project's ruff settings ([tool.ruff] in pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUFF = Path(sys.executable).with_name("ruff")


def test_ruff_is_clean():
    done = subprocess.run([str(RUFF), "check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]


def test_ruff_finds_what_it_is_set_to_find(tmp_path):
    """The settings are read and catch an undefined name and an over-long line (a check that cannot pass vacuously)."""
    bad = tmp_path / "bad.py"
    bad.write_text("x = undefined_name\n" + "y = '" + "a" * 200 + "'\n")
    done = subprocess.run([str(RUFF), "check", "--no-cache", "--config", str(ROOT / "pyproject.toml"), str(bad)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "F821" in done.stdout and "E501" in done.stdout, done.stdout


SNAKEFMT = Path(sys.executable).with_name("snakefmt")
WORKFLOW = ["Snakefile", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "workflow" / "rules").glob("*.smk"))]


def test_snakefmt_is_clean():
    """The Snakefile and every rule file are formatted ([tool.snakefmt] in pyproject.toml); the failure shows the diff."""
    done = subprocess.run([str(SNAKEFMT), "--check", "--diff", *WORKFLOW], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]


def test_snakefmt_finds_what_it_is_set_to_find(tmp_path):
    """The settings are read: a badly indented rule is flagged (a check that cannot pass vacuously)."""
    bad = tmp_path / "bad.smk"
    bad.write_text('rule x:\n  output: "a"\n  shell: "touch {output}"\n')
    done = subprocess.run([str(SNAKEFMT), "--check", "--config", str(ROOT / "pyproject.toml"), str(bad)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1, done.stdout + done.stderr
