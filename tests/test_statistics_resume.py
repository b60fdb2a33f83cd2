"""Statistics runs grow and resume seed by seed: finished seeds are never planned again.

One seed of stages 1 and 2 runs for real (small GA) in a scratch copy of the workflow; the
plan for three seeds must then hold exactly the two missing seed jobs, with seed 0 and its
file left alone, although the config (statistics_seeds) changed in between.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
WORKFLOW_FILES = ["Snakefile", "workflow", "config", "profiles", "data"]
SMALL = {"stage1": {"frequencies_hz": [1.0], "extra_frequencies_hz": [], "max_generations": 2, "ga": {"population": 16}},
         "stage2": {"max_generations": 2, "ga": {"population": 16},
                    "sweeps": {name: {"frequencies_hz": [1.0], "phases_deg": [90]} for name in
                               yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["stage2"]["sweeps"]}},
         "canonical": {"frequencies_hz": [1.0]}}  # the dry run wants every stage's frequencies on the grid


def snakemake(workdir: Path, seeds: int, *args: str) -> str:
    config = {"stage1": {**SMALL["stage1"], "statistics_seeds": seeds}, "stage2": SMALL["stage2"],
              "canonical": SMALL["canonical"]}
    (workdir / f"seeds{seeds}.yaml").write_text(yaml.safe_dump(config))
    proc = subprocess.run([sys.executable, "-m", "snakemake", *args, "--cores", "2", "--configfile", f"seeds{seeds}.yaml"],
                          cwd=workdir, env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout + proc.stderr


def planned_jobs(plan: str) -> dict[str, int]:
    """rule -> job count from the "Job stats" table of a dry run."""
    table = plan.split("Job stats:", 1)[1].split("total", 1)[0]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", table, re.M)}


def test_more_seeds_plan_only_the_missing_ones(tmp_path):
    for name in WORKFLOW_FILES:
        src = ROOT / name
        (shutil.copytree(src, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__")) if src.is_dir()
         else shutil.copy2(src, tmp_path / name))
    seed0 = tmp_path / "results" / "statistics" / "seed_0" / "stage2.csv"
    snakemake(tmp_path, 1, "results/statistics/stage2.csv")
    assert seed0.is_file()
    before = seed0.stat().st_mtime_ns

    plan = snakemake(tmp_path, 3, "results/statistics/stage2.csv", "-n")
    jobs = planned_jobs(plan)
    assert jobs.get("stage2_phase_seed") == 2, jobs
    assert sorted(re.findall(r"wildcards: seed=(\d+)", plan)) == ["1", "2"]
    assert set(jobs) == {"stage2_phase_seed", "stage2_phase_statistics"}, jobs
    assert seed0.stat().st_mtime_ns == before
