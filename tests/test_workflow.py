"""The Snakemake workflow parses, lists every stage, and lints clean."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
STAGES = ("gait_ingest", "half_centre", "stage1_frequency", "stage2_phase", "canonical", "human_controller", "report")


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([SNAKEMAKE, *args], cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_dry_run_lists_every_stage():
    out = _run("-n", "--forceall", "--quiet", "rules")
    assert out.returncode == 0, out.stderr[-2000:]
    text = out.stdout + out.stderr
    assert "Job stats:" in text, text[-2000:]
    for stage in STAGES:
        # a whole row of the job-stats table: the rule name alone, then its job count, so a
        # stage is not "found" in a longer rule name it prefixes (half_centre_runs, report_provenance)
        row = re.compile(rf"^{re.escape(stage)}\s+[1-9]\d*\s*$", re.MULTILINE)
        assert row.search(text), f"rule {stage} is not scheduled by `snakemake -n`"


def test_lint_is_clean():
    out = _run("--lint")
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
