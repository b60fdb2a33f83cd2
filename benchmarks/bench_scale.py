"""Scale benchmark (issue 24 item 4): the statistics preset's seed jobs against the number of seeds, locally and
through the SLURM profile.

For each size N (default 5, 10, 20 stage seeds; N / 5 human seeds per joint) the preset's per-seed jobs run from
clean of their outputs (the gait cycle they read is made once beforehand, untimed) in a workflow extracted from
git (`git archive`, commit `--commit`, default HEAD): stages 1 + 2 for seeds 0 .. N-1 (one job per seed) and the
human-controller protocol for seeds 1 .. N/5 and both joints (one job per joint and seed). Locally with
`--cores 2`; with `--slurm` also through `profiles/slurm` on a one-node SLURM cluster started here
(tests/cluster/start_slurm.sh, on ports of its own) and stopped afterwards. Reported per run: Snakemake jobs,
SLURM jobs (sbatch submissions), wall time, CPU time (local: the whole process tree; SLURM: the jobs' own CPU
from their benchmark files plus Snakemake's), and the fit of wall time against seeds (seconds per seed and the
fixed part), extrapolated to the preset's 100 seeds.

Writes reports/benchmarks/scale.json, scale.md and scale.png. The machine may be shared: the load average before
each run is recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "benchmarks"
CORES = 2
PRESET_SEEDS = 100
SLURM_PORTS = {"CPG_SLURM_CTLD_PORT": "16917", "CPG_SLURM_SLURMD_PORT": "16918", "CPG_SLURM_DBD_PORT": "16919",
               "CPG_SLURM_DB_PORT": "16920"}


def load() -> float:
    return round(os.getloadavg()[0], 2)


def workflow_tree(commit: str, path: Path) -> Path:
    path.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", commit], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(path)], input=archive, check=True)
    return path


def targets(stage_seeds: int, human_seeds: int) -> list[str]:
    out = [f"results/statistics/seed_{s}/stage2.csv" for s in range(stage_seeds)]
    return out + [f"results/human/statistics/{j}_seed{s}.json" for j in ("hip", "knee") for s in range(1, human_seeds + 1)]


def run(work: Path, args: list[str], env: dict) -> dict:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=work, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"snakemake {' '.join(args[:6])} ... failed in {work}:\n{proc.stderr[-3000:]}")
    log = proc.stderr + proc.stdout
    return {"wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), "log": log}


def job_cpu(work: Path) -> float:
    """Sum of the seed jobs' sampled CPU times (Snakemake benchmark files)."""
    files = list((work / "results" / "benchmarks").rglob("*.tsv"))
    files = [f for f in files if f.parent.name in ("stage2_phase", "human_controller_seed") and "seed" in f.stem]
    return float(sum(pd.read_csv(f, sep="\t")["cpu_time"].iloc[-1] for f in files))


def clean_seed_outputs(work: Path) -> None:
    for path in ("results/statistics", "results/human/statistics", "results/benchmarks/stage2_phase",
                 "results/benchmarks/human_controller_seed", "logs/slurm", ".snakemake/slurm_logs"):
        shutil.rmtree(work / path, ignore_errors=True)


def measure(work: Path, sizes: list[int], mode: str, env: dict) -> list[dict]:
    rows = []
    for n in sizes:
        stage, human = n, max(1, n // 5)
        (work / "scale.yaml").write_text(yaml.safe_dump({"stage1": {"statistics_seeds": stage},
                                                          "human": {"statistics_seeds": list(range(1, human + 1))}}))
        clean_seed_outputs(work)
        extra = ["--cores", str(CORES)] if mode == "local" else \
            ["--profile", "profiles/slurm", "--slurm-init-seconds-before-status-checks", "2"]
        load_before = load()
        r = run(work, [*targets(stage, human), *extra, "--configfile", "config/presets/statistics.yaml", "scale.yaml"], env)
        jobs = len(targets(stage, human))  # one Snakemake job per requested seed file
        submitted = r["log"].count("has been submitted with SLURM jobid")
        cpu = r["cpu_s"] if mode == "local" else r["cpu_s"] + job_cpu(work)
        rows.append({"mode": mode, "stage_seeds": stage, "human_seeds_per_joint": human, "snakemake_jobs": jobs,
                     "slurm_jobs": submitted if mode == "slurm" else 0, "load_before": load_before,
                     "wall_s": round(r["wall_s"], 1), "cpu_s": round(cpu, 1), "seed_jobs_cpu_s": round(job_cpu(work), 1)})
        print(rows[-1], flush=True)
    return rows


def fit(rows: list[dict]) -> dict:
    """wall = fixed + per_seed * stage seeds (least squares), and the preset's 100 seeds from it."""
    x = np.array([r["stage_seeds"] for r in rows], dtype=float)
    y = np.array([r["wall_s"] for r in rows], dtype=float)
    per_seed, fixed = np.polyfit(x, y, 1) if len(rows) > 1 else (y[0] / x[0], 0.0)
    cpu_per_seed = float(np.polyfit(x, [r["cpu_s"] for r in rows], 1)[0]) if len(rows) > 1 else rows[0]["cpu_s"] / x[0]
    return {"wall_per_seed_s": round(float(per_seed), 2), "wall_fixed_s": round(float(fixed), 1),
            "cpu_per_seed_s": round(cpu_per_seed, 2),
            "preset_wall_min": round((fixed + per_seed * PRESET_SEEDS) / 60, 1)}


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for mode, marker in (("local", "o"), ("slurm", "s")):
        sel = [r for r in rows if r["mode"] == mode]
        if sel:
            x = [r["stage_seeds"] for r in sel]
            ax.plot(x, [r["wall_s"] for r in sel], marker=marker, label=f"{mode}: wall")
            ax.plot(x, [r["cpu_s"] for r in sel], marker=marker, linestyle="--", label=f"{mode}: CPU")
    ax.set_xlabel("stage seeds (human seeds per joint = seeds / 5)")
    ax.set_ylabel("s")
    ax.set_title(f"Statistics preset's seed jobs on {CORES} cores")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def markdown(result: dict) -> str:
    lines = ["# Scale: the statistics preset against seeds", "",
             f"`python benchmarks/bench_scale.py` on {result['machine']}, commit {result['commit']}, {result['date']}.",
             "The preset's seed jobs for N stage seeds (stages 1 + 2, one job per seed) and N / 5 human seeds per joint "
             "(one job per joint and seed), from clean of their outputs; CPU: local = the whole process tree, SLURM = "
             "the jobs' sampled CPU (benchmark files) + Snakemake's own. The machine is shared (load before each run).", "",
             "| mode | stage seeds | human seeds per joint | Snakemake jobs | SLURM jobs | load before | wall s | CPU s | "
             "seed jobs' CPU s |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['mode']} | {r['stage_seeds']} | {r['human_seeds_per_joint']} | {r['snakemake_jobs']} | {r['slurm_jobs']} | "
              f"{r['load_before']} | {r['wall_s']} | {r['cpu_s']} | {r['seed_jobs_cpu_s']} |" for r in result["rows"]]
    lines += ["", "| mode | wall s per stage seed | fixed wall s | CPU s per stage seed | "
              "100 stage + 20 human seeds per joint, wall (min) |",
              "| --- | --- | --- | --- | --- |"]
    lines += [f"| {m} | {f['wall_per_seed_s']} | {f['wall_fixed_s']} | {f['cpu_per_seed_s']} | {f['preset_wall_min']} |"
              for m, f in result["fits"].items()]
    return "\n".join(lines + ["", "![time against seeds](scale.png)", ""])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20], help="stage seeds per run (default 5 10 20)")
    parser.add_argument("--commit", default="HEAD")
    parser.add_argument("--slurm", action="store_true", help="also through profiles/slurm on a local one-node cluster")
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", args.commit], cwd=ROOT, capture_output=True, text=True,
                            check=True).stdout.strip()
    result = {"machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs)", "commit": commit,
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "rows": [], "fits": {}}
    with tempfile.TemporaryDirectory(prefix="bench-scale-") as tmp:
        work = workflow_tree(args.commit, Path(tmp) / "work")
        env = dict(os.environ, PYTHONPATH=str(work), NUMBA_CACHE_DIR=str(Path(tmp) / "numba"))
        run(work, ["results/gait/cycle.csv", "--cores", str(CORES)], env)  # the human seeds' input, untimed
        result["rows"] += measure(work, args.sizes, "local", env)
        if args.slurm:
            state = Path(tmp) / "slurm"
            cluster = dict(env, CPG_SLURM_DIR=str(state), **SLURM_PORTS)
            scripts = ROOT / "tests" / "cluster"
            started = subprocess.run(["bash", str(scripts / "start_slurm.sh"), str(state)], env=cluster, capture_output=True,
                                     text=True)
            if started.returncode != 0:
                sys.exit(f"start_slurm.sh failed:\n{started.stderr[-2000:]}")
            try:
                result["rows"] += measure(work, args.sizes, "slurm", dict(cluster, SLURM_CONF=str(state / "slurm.conf")))
            finally:
                subprocess.run(["bash", str(scripts / "stop_slurm.sh"), str(state)], env=cluster, capture_output=True)
    for mode in ("local", "slurm"):
        rows = [r for r in result["rows"] if r["mode"] == mode]
        if rows:
            result["fits"][mode] = fit(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "scale.json").write_text(json.dumps(result, indent=1) + "\n")
    (OUT / "scale.md").write_text(markdown(result))
    plot(result["rows"], OUT / "scale.png")
    print(markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
