"""Pipeline benchmark: the default pipeline from clean on 2 cores, and the time per seed of the
100-seed statistics preset (config/presets/statistics.yaml).

1. Issue 14's comparison: the pipeline as it was when issue 14 measured 132 s (commit
   ISSUE_COMMIT, extracted from git with its own library) and today's workflow, both asked for
   the same outputs (every file the old workflow made, its report aside) from clean, in this
   run, each with an empty numba cache. Reported: both wall times and their ratio against
   the issue's goal (75 s from 132 s).
2. Full pipeline: the workflow is copied into a scratch directory and `snakemake --cores 2` runs
   it from nothing (numba's on-disk cache of the kernel stays warm, as after `make install`).
   Reported: wall time, the sum of every job's own time (Snakemake benchmark files) and their
   ratio (how well the 2 cores are used), and the slowest jobs.
3. Statistics preset: the preset's per-seed jobs for a sample of its seeds (default 10 stage
   seeds and 3 human seeds per joint; all 100 with --all-seeds), timed per job. Reported: time
   per seed (median, max), and the preset's whole seed work extrapolated to 100 seeds on 2 cores.

Writes reports/benchmarks/pipeline.json and pipeline.md. The machine may be shared, so the load
average before each part is recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "benchmarks"
WORKFLOW_FILES = ["Snakefile", "workflow", "config", "profiles", "data", "reports"]
CORES = 2
PRESET = ROOT / "config" / "presets" / "statistics.yaml"
SEED_RULES = ("stage2_phase_seed", "human_controller_seed")
#: HEAD when issue 14 measured the default pipeline at 132 s on 2 cores (goal: 75 s).
ISSUE_COMMIT = "ac51f29"
ISSUE_BEFORE_S, ISSUE_GOAL_S = 132.0, 75.0


def scratch_copy(path: Path) -> Path:
    path.mkdir(parents=True)
    for name in WORKFLOW_FILES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, path / name, ignore=shutil.ignore_patterns("__pycache__"))
        elif src.exists():
            shutil.copy2(src, path / name)
    return path


def snakemake(workdir: Path, *args: str, library: Path = ROOT, numba_cache: Path | None = None) -> float:
    """Run Snakemake in workdir with the library in `library` (this checkout); its wall time in seconds."""
    env = dict(os.environ, PYTHONPATH=str(library))
    if numba_cache is not None:
        env["NUMBA_CACHE_DIR"] = str(numba_cache)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", str(CORES), *args], cwd=workdir, env=env,
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"snakemake {' '.join(args)} failed in {workdir}:\n{proc.stderr[-3000:]}")
    return wall


def job_times(workdir: Path) -> pd.DataFrame:
    """rule, job (benchmark file stem), seconds: from every Snakemake benchmark file of the run.

    Benchmark files sit in one folder per stage (results/benchmarks/<folder>/<job>.tsv); the
    per-seed jobs are told apart by name (stage seeds: stage2_phase/seed_<n>).
    """
    rows = []
    for path in sorted((workdir / "results" / "benchmarks").rglob("*.tsv")):
        seconds = float(pd.read_csv(path, sep="\t")["s"].iloc[-1])
        folder = path.parent.name
        rule = "stage2_phase_seed" if folder == "stage2_phase" and path.stem.startswith("seed_") else folder
        rows.append({"rule": rule, "job": path.stem, "s": seconds})
    return pd.DataFrame(rows)


def load() -> float:
    return round(os.getloadavg()[0], 2)


def workflow_outputs(workdir: Path, library: Path) -> list[str]:
    """Every file the workflow in workdir makes for its default target (`snakemake --summary`), its report aside."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--summary", "--cores", "1"], cwd=workdir, capture_output=True,
                          text=True, env=dict(os.environ, PYTHONPATH=str(library)))
    if proc.returncode != 0:
        sys.exit(f"snakemake --summary failed in {workdir}:\n{proc.stderr[-3000:]}")
    rows = [line.split("\t") for line in proc.stdout.splitlines()[1:] if line.strip()]
    return sorted(path for path, _, rule, *_ in rows if not rule.startswith("report"))


def issue_comparison(tmp: Path) -> dict:
    """Issue 14's workflow and today's, the same outputs from clean, one after the other in this run."""
    before = tmp / "issue"
    before.mkdir()
    archive = subprocess.run(["git", "archive", ISSUE_COMMIT], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(before)], input=archive, check=True)
    targets = workflow_outputs(before, before)
    now = scratch_copy(tmp / "now")
    runs = {}
    for name, work, library in (("issue", before, before), ("now", now, ROOT)):
        load_before = load()
        wall = snakemake(work, *targets, library=library, numba_cache=tmp / f"numba-{name}")
        runs[name] = {"load_before": load_before, "wall_s": round(wall, 1), "jobs": int(len(job_times(work)))}
    ratio = runs["now"]["wall_s"] / runs["issue"]["wall_s"]
    return {"commit": ISSUE_COMMIT, "outputs": len(targets), **runs, "ratio": round(ratio, 3),
            "goal_ratio": round(ISSUE_GOAL_S / ISSUE_BEFORE_S, 3), "meets_goal": ratio <= ISSUE_GOAL_S / ISSUE_BEFORE_S}


def issue_comparison_lines(cmp: dict) -> list[str]:
    verdict = "meets" if cmp["meets_goal"] else "BELOW"
    return [
        "## Issue 14's goal: the same outputs, then and now", "",
        f"Issue 14 measured the default pipeline at {ISSUE_BEFORE_S:.0f} s on 2 cores (commit {cmp['commit']}) and asked "
        f"for {ISSUE_GOAL_S:.0f} s. Both workflows ran here from clean for the same {cmp['outputs']} files (everything "
        f"the workflow of {cmp['commit']} makes, its report aside), one after the other, each with an empty numba cache.", "",
        "| workflow | load before | jobs | wall time |", "| --- | --- | --- | --- |",
        f"| {cmp['commit']} (issue 14) | {cmp['issue']['load_before']} | {cmp['issue']['jobs']} | {cmp['issue']['wall_s']} s |",
        f"| today | {cmp['now']['load_before']} | {cmp['now']['jobs']} | {cmp['now']['wall_s']} s |", "",
        f"Today / issue 14: **{cmp['ratio']}** (goal <= {cmp['goal_ratio']} = {ISSUE_GOAL_S:.0f} / {ISSUE_BEFORE_S:.0f}: "
        f"{verdict}).", "",
    ]


def full_pipeline(tmp: Path) -> dict:
    work = scratch_copy(tmp / "full")
    load_before = load()
    wall = snakemake(work)
    jobs = job_times(work)
    by_rule = jobs.groupby("rule")["s"].agg(["count", "sum", "max"]).sort_values("sum", ascending=False)
    return {"load_before": load_before, "wall_s": round(wall, 1), "jobs": int(len(jobs)),
            "job_seconds_sum": round(float(jobs["s"].sum()), 1),
            "cores_used": round(float(jobs["s"].sum()) / wall, 2),
            "slowest_rules": [{"rule": r, "jobs": int(v["count"]), "sum_s": round(float(v["sum"]), 1),
                               "max_s": round(float(v["max"]), 1)} for r, v in by_rule.head(8).iterrows()]}


def preset_seeds(tmp: Path, stage_seeds: int, human_seeds: int) -> dict:
    """The preset's seed jobs for the first seeds of each kind; times per seed from benchmark files."""
    preset = yaml.safe_load(PRESET.read_text())
    sample = {"stage1": {"statistics_seeds": stage_seeds},
              "human": {"statistics_seeds": preset["human"]["statistics_seeds"][:human_seeds]}}
    work = scratch_copy(tmp / "preset")
    (work / "sample.yaml").write_text(yaml.safe_dump(sample))
    targets = [f"results/statistics/seed_{s}/stage2.csv" for s in range(stage_seeds)]
    targets += [f"results/human/statistics/{j}_seed{s}.json" for j in ("hip", "knee")
                for s in sample["human"]["statistics_seeds"]]
    snakemake(work, "results/gait/cycle.csv")  # the human seeds' input, not timed
    load_before = load()
    wall = snakemake(work, *targets, "--configfile", str(PRESET), "sample.yaml")
    jobs = job_times(work)
    jobs = jobs[jobs["rule"].isin(SEED_RULES)]
    out = {"load_before": load_before, "wall_s": round(wall, 1), "preset_seeds": {}}
    for rule, per_seed in (("stage2_phase_seed", 1), ("human_controller_seed", 2)):
        times = jobs.loc[jobs["rule"] == rule, "s"]
        seeds_in_preset = preset["stage1"]["statistics_seeds"] if rule == "stage2_phase_seed" \
            else len(preset["human"]["statistics_seeds"])
        # one stage seed = one job (stages 1 + 2); one human seed = two jobs (hip, knee)
        seed_s = float(times.mean()) * per_seed
        out["preset_seeds"][rule] = {
            "jobs_timed": int(len(times)), "job_median_s": round(float(times.median()), 2),
            "job_max_s": round(float(times.max()), 2), "seconds_per_seed": round(seed_s, 2),
            "seeds_in_preset": seeds_in_preset,
            "preset_estimate_2_cores_min": round(seed_s * seeds_in_preset / CORES / 60, 1)}
    return out


def full_pipeline_lines(full: dict) -> list[str]:
    return [
        "## Default pipeline from clean", "",
        "| quantity | value |", "| --- | --- |",
        f"| load average before | {full['load_before']} |",
        f"| wall time | {full['wall_s']} s |",
        f"| jobs | {full['jobs']} |",
        f"| sum of job times | {full['job_seconds_sum']} s |",
        f"| cores kept busy (sum / wall) | {full['cores_used']} of {CORES} |", "",
        "| slowest stages (benchmark folder; total job time) | jobs | total s | longest job s |", "| --- | --- | --- | --- |",
        *[f"| {r['rule']} | {r['jobs']} | {r['sum_s']} | {r['max_s']} |" for r in full["slowest_rules"]], "",
    ]


def write_markdown(result: dict, path: Path) -> None:
    full, seeds = result["full_pipeline"], result["statistics_preset"]
    lines = [
        "# Pipeline benchmark", "",
        f"`python benchmarks/bench_pipeline.py` on {result['machine']}, {CORES} cores, {result['date']}.",
        "The machine is shared: the load average before each part is recorded; job times include waiting for a core.", "",
    ]
    if result.get("issue_comparison"):
        lines += issue_comparison_lines(result["issue_comparison"])
    if full:
        lines += full_pipeline_lines(full)
    else:
        lines += ["## Default pipeline from clean", "", "Not measured in this run (`--skip-full`).", ""]
    lines += [
        "## Statistics preset (config/presets/statistics.yaml): time per seed", "",
        f"A sample of the preset's seed jobs, run on {CORES} cores (load average before: {seeds['load_before']}, "
        f"wall {seeds['wall_s']} s).", "",
        "| seed job | jobs timed | median job s | max job s | s per seed | seeds in preset | preset on 2 cores (min) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
        *[f"| {rule} | {v['jobs_timed']} | {v['job_median_s']} | {v['job_max_s']} | {v['seconds_per_seed']} | "
          f"{v['seeds_in_preset']} | {v['preset_estimate_2_cores_min']} |" for rule, v in seeds["preset_seeds"].items()],
        "", "A stage seed is one job (stage 1 and every stage-2 sweep); a human seed is two jobs (hip, knee).",
        "The preset estimate is seconds per seed x seeds / 2 cores (the seed jobs are single-threaded).", "",
    ]
    path.write_text("\n".join(lines))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stage-seeds", type=int, default=10, help="stage seeds of the preset to time (default 10)")
    parser.add_argument("--human-seeds", type=int, default=3, help="human seeds per joint to time (default 3)")
    parser.add_argument("--all-seeds", action="store_true", help="time all 100 seeds of each kind (hours)")
    parser.add_argument("--skip-full", action="store_true", help="not the full pipeline (the last run's numbers stay)")
    parser.add_argument("--skip-issue", action="store_true", help="not issue 14's comparison (the last run's numbers stay)")
    parser.add_argument("--skip-preset", action="store_true", help="not the preset's seeds (the last run's numbers stay)")
    args = parser.parse_args()
    if args.all_seeds:
        args.stage_seeds, args.human_seeds = 100, 100
    OUT.mkdir(parents=True, exist_ok=True)
    previous = json.loads((OUT / "pipeline.json").read_text()) if (OUT / "pipeline.json").exists() else {}
    result = {"machine": f"{platform.node()} ({platform.processor() or platform.machine()}, {os.cpu_count()} CPUs)",
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    with tempfile.TemporaryDirectory(prefix="bench-pipeline-") as tmp:
        result["issue_comparison"] = previous.get("issue_comparison") if args.skip_issue else issue_comparison(Path(tmp))
        result["full_pipeline"] = previous.get("full_pipeline") if args.skip_full else full_pipeline(Path(tmp))
        result["statistics_preset"] = (previous.get("statistics_preset") if args.skip_preset
                                       else preset_seeds(Path(tmp), args.stage_seeds, args.human_seeds))
    (OUT / "pipeline.json").write_text(json.dumps(result, indent=1) + "\n")
    write_markdown(result, OUT / "pipeline.md")
    print((OUT / "pipeline.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
