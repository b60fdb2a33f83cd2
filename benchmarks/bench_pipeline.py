"""Pipeline benchmark: the default pipeline from clean on 2 cores, and the time per seed of the
100-seed statistics preset (config/presets/statistics.yaml).

1. Issue 14's comparison: the pipeline as it was when issue 14 measured 132 s (commit
   ISSUE_COMMIT, extracted from git with its own library) and today's workflow, both asked for
   the same outputs (every file the old workflow made, its report aside) from clean, in this
   run, each with an empty numba cache. Reported: both wall times and their ratio against
   the issue's goal (75 s from 132 s).
2. Full pipeline, before and after: the workflow of a commit (`--after`, default HEAD) and, with
   `--before COMMIT`, of an earlier one, each extracted from git with its own library (`git archive`,
   so nobody's uncommitted edits count) and run by `snakemake --cores 2` from nothing with an empty
   numba cache (a fresh clone's first `make pipeline`), one after the other in this run.
   Reported per run: wall time, CPU time of the whole process tree (user + sys, robust to a shared
   machine), the sum of every job's own time (Snakemake benchmark files), cores kept busy (sum / wall),
   the critical path (the longest chain of jobs through the DAG read from Snakemake's log, weighted by
   the jobs' benchmark times: the wall time no number of cores can beat) and the time per rule, as a
   before / after table. Without `--before`, "before" is the previous run's numbers in pipeline.json.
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
import re
import resource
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
    return snakemake_run(workdir, *args, library=library, numba_cache=numba_cache)["wall_s"]


def snakemake_run(workdir: Path, *args: str, library: Path = ROOT, numba_cache: Path | None = None) -> dict:
    """Run Snakemake in workdir: wall time, CPU time of the process tree (user + sys) and the run's log."""
    env = dict(os.environ, PYTHONPATH=str(library))
    if numba_cache is not None:
        env["NUMBA_CACHE_DIR"] = str(numba_cache)
    cpu_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", str(CORES), *args], cwd=workdir, env=env,
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    cpu_after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"snakemake {' '.join(args)} failed in {workdir}:\n{proc.stderr[-3000:]}")
    cpu = (cpu_after.ru_utime - cpu_before.ru_utime) + (cpu_after.ru_stime - cpu_before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "log": proc.stderr + proc.stdout}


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


_JOB_HEAD = re.compile(r"^(?:local)?rule (\w+):$")
_JOB_FIELD = re.compile(r"^\s+(input|output|log|jobid|benchmark|wildcards): (.*)$")


def jobs_from_log(text: str) -> dict[int, dict]:
    """jobid -> {rule, inputs, outputs, benchmark, wildcards} from Snakemake's run log (one block per job started)."""
    jobs, current = {}, None
    for line in text.splitlines():
        head = _JOB_HEAD.match(line)
        if head:
            current = {"rule": head.group(1), "input": "", "output": "", "benchmark": "", "wildcards": ""}
            continue
        field = _JOB_FIELD.match(line) if current is not None else None
        if field:
            current[field.group(1)] = field.group(2).strip()
            if field.group(1) == "jobid":
                jobs[int(field.group(2))] = current
        elif current is not None and not line.startswith(" "):
            current = None
    split = lambda s: [p.strip() for p in s.split(",") if p.strip()]  # noqa: E731
    return {jid: {"rule": j["rule"], "inputs": split(j["input"]), "outputs": split(j["output"]),
                  "benchmark": j["benchmark"], "wildcards": j["wildcards"]} for jid, j in jobs.items()}


def job_edges(jobs: dict[int, dict]) -> dict[int, set[int]]:
    """jobid -> the jobids whose outputs it reads (an input equal to, or inside, another job's output)."""
    producer = {out.rstrip("/"): jid for jid, j in jobs.items() for out in j["outputs"]}
    deps = {}
    for jid, j in jobs.items():
        found = set()
        for path in j["inputs"]:
            p = path.rstrip("/")
            while p:
                if p in producer and producer[p] != jid:
                    found.add(producer[p])
                    break
                p = p.rpartition("/")[0]
        deps[jid] = found
    return deps


def critical_path(jobs: dict[int, dict], seconds: dict[int, float]) -> tuple[float, list[int]]:
    """The longest chain of jobs through the DAG, weighted by each job's time (0 without a benchmark): (s, jobids)."""
    deps = job_edges(jobs)
    best: dict[int, tuple[float, list[int]]] = {}

    def longest(jid: int) -> tuple[float, list[int]]:
        if jid not in best:
            before = max((longest(d) for d in deps[jid]), key=_weight, default=(0.0, []))
            best[jid] = (before[0] + seconds.get(jid, 0.0), before[1] + [jid])
        return best[jid]

    return max((longest(j) for j in jobs), key=_weight, default=(0.0, []))


def _weight(chain: tuple[float, list[int]]) -> tuple[float, int]:
    return chain[0], len(chain[1])  # on equal times the chain through more jobs (to the final target)


def workflow_tree(commit: str, path: Path) -> Path:
    """The repository at `commit` (workflow, config, data and library) extracted into path."""
    path.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", commit], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(path)], input=archive, check=True)
    return path


def commit_id(commit: str) -> str:
    return subprocess.run(["git", "rev-parse", "--short", commit], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()


def pipeline_numbers(work: Path, log: str) -> dict:
    """Jobs, per-rule times and the critical path of a finished run in work, from its log and benchmark files.

    Two times per job: `s`, its wall time (which includes waiting for a core on a shared machine), and `cpu_s`,
    Snakemake's sampled CPU time of the job's processes (short-lived children such as the compilers can be missed;
    the run's total CPU time is measured over the whole process tree instead)."""
    jobs = jobs_from_log(log)
    seconds, cpu = {}, {}
    for jid, j in jobs.items():
        if j["benchmark"] and (work / j["benchmark"]).exists():
            row = pd.read_csv(work / j["benchmark"], sep="\t").iloc[-1]
            seconds[jid], cpu[jid] = float(row["s"]), float(row["cpu_time"])
    per_rule: dict[str, dict] = {}
    for jid, j in jobs.items():
        r = per_rule.setdefault(j["rule"], {"jobs": 0, "sum_s": 0.0, "max_s": 0.0, "cpu_s": 0.0})
        r["jobs"] += 1
        r["sum_s"] += seconds.get(jid, 0.0)
        r["max_s"] = max(r["max_s"], seconds.get(jid, 0.0))
        r["cpu_s"] += cpu.get(jid, 0.0)
    per_rule = {k: {key: round(x, 1) if isinstance(x, float) else x for key, x in v.items()}
                for k, v in sorted(per_rule.items(), key=lambda kv: -kv[1]["sum_s"])}
    paths = {}
    for name, weights in (("critical_path", seconds), ("critical_path_cpu", cpu)):
        path_s, path = critical_path(jobs, weights)
        paths[name] = {"s": round(path_s, 1), "jobs": [
            {"rule": jobs[j]["rule"], "wildcards": jobs[j]["wildcards"], "s": round(weights.get(j, 0.0), 1)} for j in path]}
    return {"jobs": len(jobs), "job_seconds_sum": round(sum(seconds.values()), 1), "job_cpu_sum": round(sum(cpu.values()), 1),
            "per_rule": per_rule, **paths}


def full_pipeline(tmp: Path, commit: str, label: str) -> dict:
    work = workflow_tree(commit, tmp / label)
    load_before = load()
    run = snakemake_run(work, library=work, numba_cache=tmp / f"numba-{label}")
    numbers = pipeline_numbers(work, run["log"])
    return {"commit": commit_id(commit), "load_before": load_before, "load_after": load(), "wall_s": round(run["wall_s"], 1),
            "cpu_s": round(run["cpu_s"], 1), **numbers,
            "cores_used": round(numbers["job_seconds_sum"] / run["wall_s"], 2)}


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


def full_pipeline_lines(full: dict, before: dict | None) -> list[str]:
    runs = [("before", before), ("after", full)] if before else [("after", full)]
    def value(run: dict, key: str, unit: str = "") -> str:
        found = run.get(key)
        found = found["s"] if isinstance(found, dict) else found
        return "not measured" if found is None else f"{found}{unit}"

    rows = (("load average before", "load_before", ""), ("wall time", "wall_s", " s"), ("CPU time (user + sys)", "cpu_s", " s"),
            ("jobs", "jobs", ""), ("sum of job times", "job_seconds_sum", " s"),
            ("sum of job CPU times (sampled)", "job_cpu_sum", " s"),
            ("critical path (longest chain by job times)", "critical_path", " s"),
            ("critical path by job CPU times", "critical_path_cpu", " s"),
            ("cores kept busy (sum / wall)", "cores_used", f" of {CORES}"))
    lines = [
        "## Default pipeline from clean", "",
        "| quantity | " + " | ".join(f"{name} ({run.get('commit', run.get('date', ''))})" for name, run in runs) + " |",
        "| --- |" + " --- |" * len(runs),
        *[f"| {title} | " + " | ".join(value(run, key, unit) for _, run in runs) + " |" for title, key, unit in rows],
        "",
    ]
    for name, run in runs:
        for key in ("critical_path", "critical_path_cpu"):
            if run.get(key):
                chain = " -> ".join(f"{j['rule']}{'[' + j['wildcards'] + ']' if j['wildcards'] else ''} {j['s']} s"
                                    for j in run[key]["jobs"] if j["s"] > 0)
                lines += [f"{'Critical path' if key == 'critical_path' else 'By CPU time'} {name}: {chain}.", ""]
    rules = full.get("per_rule") or {r["rule"]: r for r in full.get("slowest_rules", [])}
    old = (before or {}).get("per_rule") or {r["rule"]: r for r in (before or {}).get("slowest_rules", [])}
    weight = lambda r: max(rules.get(r, {}).get("cpu_s", rules.get(r, {}).get("sum_s", 0)),  # noqa: E731
                           old.get(r, {}).get("cpu_s", old.get(r, {}).get("sum_s", 0)))
    names = sorted(set(rules) | set(old), key=lambda r: (-weight(r), r))
    cell = lambda r, k: "" if r is None or k not in r else f"{r[k]}"  # noqa: E731
    lines += ["Per rule: jobs, the sum of the jobs' wall times (s, load-dependent) and of their sampled CPU times (CPU s), "
              "by CPU time.", "",
              "| rule | jobs before | s before | CPU s before | jobs after | s after | CPU s after | longest job after s | "
              "after / before (CPU) |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name in names:
        a, b = rules.get(name), old.get(name)
        ratio = f"{a['cpu_s'] / b['cpu_s']:.2f}" if a and b and b.get("cpu_s") and "cpu_s" in a else ""
        lines.append(f"| {name} | {cell(b, 'jobs')} | {cell(b, 'sum_s')} | {cell(b, 'cpu_s')} | {cell(a, 'jobs')} | "
                     f"{cell(a, 'sum_s')} | {cell(a, 'cpu_s')} | {cell(a, 'max_s')} | {ratio} |")
    return lines + [""]


def write_markdown(result: dict, path: Path) -> None:
    full, seeds = result["full_pipeline"], result["statistics_preset"]
    lines = [
        "# Pipeline benchmark", "",
        f"`python benchmarks/bench_pipeline.py` on {result['machine']}, {CORES} cores, {result['date']}.",
        "The machine is shared: the load average before each part is recorded; job times include waiting for a core.", "",
    ]
    if result.get("kept_from_previous"):
        lines += [f"Not measured in this run, kept from the previous one: {', '.join(result['kept_from_previous'])}.", ""]
    if result.get("issue_comparison"):
        lines += issue_comparison_lines(result["issue_comparison"])
    if full:
        lines += full_pipeline_lines(full, result.get("full_pipeline_before"))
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
    parser.add_argument("--after", default="HEAD", help="commit whose default pipeline is measured (default HEAD)")
    parser.add_argument("--before", help="an earlier commit measured in the same run (default: the last run's numbers)")
    parser.add_argument("--before-json", type=Path, help="the before numbers from this file (a full_pipeline entry of an earlier "
                        "run, e.g. of the same machine the same day when it is too loaded for two runs)")
    parser.add_argument("--skip-issue", action="store_true", help="not issue 14's comparison (the last run's numbers stay)")
    parser.add_argument("--skip-preset", action="store_true", help="not the preset's seeds (the last run's numbers stay)")
    args = parser.parse_args()
    if args.all_seeds:
        args.stage_seeds, args.human_seeds = 100, 100
    OUT.mkdir(parents=True, exist_ok=True)
    previous = json.loads((OUT / "pipeline.json").read_text()) if (OUT / "pipeline.json").exists() else {}
    result = {"machine": f"{platform.node()} ({platform.processor() or platform.machine()}, {os.cpu_count()} CPUs)",
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    result["kept_from_previous"] = [name for name, skip in (("issue 14's comparison", args.skip_issue),
                                                            ("the full pipeline", args.skip_full),
                                                            ("the statistics preset", args.skip_preset)) if skip]
    with tempfile.TemporaryDirectory(prefix="bench-pipeline-") as tmp:
        result["issue_comparison"] = previous.get("issue_comparison") if args.skip_issue else issue_comparison(Path(tmp))
        if args.skip_full:
            result["full_pipeline"] = previous.get("full_pipeline")
            result["full_pipeline_before"] = previous.get("full_pipeline_before")
        else:
            if args.before:
                result["full_pipeline_before"] = full_pipeline(Path(tmp), args.before, "before")
            elif args.before_json:
                result["full_pipeline_before"] = json.loads(args.before_json.read_text())
            else:
                result["full_pipeline_before"] = {"date": previous.get("date"), **previous.get("full_pipeline", {})}
            result["full_pipeline"] = full_pipeline(Path(tmp), args.after, "after")
        result["statistics_preset"] = (previous.get("statistics_preset") if args.skip_preset
                                       else preset_seeds(Path(tmp), args.stage_seeds, args.human_seeds))
    (OUT / "pipeline.json").write_text(json.dumps(result, indent=1) + "\n")
    write_markdown(result, OUT / "pipeline.md")
    print((OUT / "pipeline.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
