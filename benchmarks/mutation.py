"""Mutation testing of the packages issue 28 names, as a benchmark-like job (`make mutation`).

A mutant is one small change of the code (an operator swapped, a constant moved, a comparison
turned round) made by cosmic-ray (pinned in constraints.txt, extra `mutation` of pyproject.toml).
The package's tests run against it: a failing test kills it, passing tests let it survive.
A survivor is either a hole in the tests or a change that cannot matter (an equivalent mutant);
benchmarks/mutation_reasons.yaml says which, for each survivor kept, and the report lists every
survivor with its reason or as UNEXPLAINED.

Everything runs in a scratch copy of a commit (`git archive`, default HEAD): cosmic-ray edits
the files it mutates in place, and the work tree is shared. Every mutant of a package costs one
run of the package's tests (5-30 s on this machine), so by default a seeded sample of
8-20 mutants per package is run (`--sample N` for N each, 0 for all); the report says how many
there were and how many ran. Not in the default test run, and not in `make benchmark`.

    .venv/bin/python benchmarks/mutation.py [--sample N] [--seed 0] [--ref HEAD] [--packages robot,...]

Writes reports/benchmarks/mutation.json and mutation.md.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
REASONS = Path(__file__).with_name("mutation_reasons.yaml")
OUT_MD = ROOT / "reports" / "benchmarks" / "mutation.md"
PYTEST = f"{sys.executable} -m pytest -x -q -p no:randomly -p no:cacheprovider -n 0"

#: package -> (modules mutated, the fast tests that guard them, pytest -k expression or None, default
#: sample). Tests that need minutes per run (the virtual robot end to end, the firmware's full export
#: and builds, the 1.5 Hz gait runs) are left out: mutants only they would kill show as survivors here.
PACKAGES = {
    "robot": (["cpg/robot"], ["tests/test_torques.py", "tests/test_robot.py"], None, 20),
    "hardware": (["cpg/hardware"], ["tests/test_hardware_constants.py", "tests/test_hardware_compare.py",
                                   "tests/test_hardware_protocol.py", "tests/test_hardware_accounting.py"], None, 20),
    "readout": (["cpg/readout"], ["tests/test_filter.py", "tests/test_angles.py"],
                "not 1p5_hz and not servo_tick and not double_bump_2", 12),
    "physics": (["cpg/physics"], ["tests/test_physics*.py"], None, 12),
    "fixed_point": (["cpg/firmware/fixed.py"], ["tests/test_firmware_avr.py"], None, 8),
}


def scratch_copy(ref: str, where: Path, *paths: str) -> str:
    """The tracked files of commit `ref` (or only `paths` of it) in `where`; returns the commit id."""
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", ref], capture_output=True, text=True,
                            check=True).stdout.strip()
    archive = subprocess.Popen(["git", "-C", str(ROOT), "archive", commit, *paths], stdout=subprocess.PIPE)
    subprocess.run(["tar", "-x", "-C", str(where)], stdin=archive.stdout, check=True)
    if archive.wait() != 0:
        raise SystemExit(f"git archive {commit} failed")
    return commit


def test_command(tree: Path, tests: list[str], select: str | None) -> tuple[list[str], list[str]]:
    """The pytest command (argv) for the package's test files present in `tree`, and those files."""
    files = sorted({str(p.relative_to(tree)) for pattern in tests for p in tree.glob(pattern)})
    return PYTEST.split() + files + (["-k", select] if select else []), files


def cosmic_ray(*args, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("cosmic-ray")
    return subprocess.run([str(exe), *args], cwd=cwd, env=env, capture_output=True, text=True)


def run_package(name: str, tree: Path, sample: int | None, seed: int, timeout_s: float, env: dict) -> dict:
    modules, tests, select, default_sample = PACKAGES[name]
    sample = default_sample if sample is None else sample
    command, files = test_command(tree, tests, select)
    t0 = time.monotonic()
    baseline = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    baseline_s = time.monotonic() - t0
    row = {"modules": modules, "tests": files + ([f"-k '{select}'"] if select else []), "baseline_s": round(baseline_s, 1)}
    if baseline.returncode != 0:
        last = (baseline.stdout + baseline.stderr).strip().splitlines()[-1:] or ["(no output)"]
        row["error"] = f"the tests fail on the unmutated code: {last[0]}"
        return row
    cfg = tree / f"mutation_{name}.toml"
    cfg.write_text("[cosmic-ray]\n"
                   f"module-path = {json.dumps(modules)}\n"
                   f"timeout = {max(timeout_s, 5 * baseline_s):.0f}\n"
                   "excluded-modules = []\n"
                   f"test-command = {json.dumps(shlex.join(command))}\n"
                   "[cosmic-ray.distributor]\nname = \"local\"\n")
    session = tree / f"mutation_{name}.sqlite"
    init = cosmic_ray("init", str(cfg), str(session), cwd=tree, env=env)
    if init.returncode != 0:
        row["error"] = f"cosmic-ray init failed: {init.stderr.strip()[-300:]}"
        return row
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    with use_db(str(session), WorkDB.Mode.open) as db:
        # job ids are random: sample by what a mutant is, so one seed picks the same mutants of the same code
        items = sorted(db.work_items, key=lambda w: (str(w.mutations[0].module_path), w.mutations[0].operator_name,
                                                     w.mutations[0].occurrence))
        ids = [w.job_id for w in items]
        chosen = set(ids) if sample <= 0 or sample >= len(ids) else set(random.Random(f"{seed}:{name}").sample(ids, sample))
        skipped = [i for i in ids if i not in chosen]
        if skipped:
            db.set_multiple_results(skipped, WorkResult(worker_outcome=WorkerOutcome.SKIPPED))
    row.update(mutants=len(ids), sampled=len(chosen))
    print(f"{name}: {len(chosen)} of {len(ids)} mutants, tests {baseline_s:.1f} s each", flush=True)
    t0 = time.monotonic()
    run = cosmic_ray("exec", str(cfg), str(session), cwd=tree, env=env)
    row["exec_s"] = round(time.monotonic() - t0, 1)
    if run.returncode != 0:
        row["error"] = f"cosmic-ray exec failed: {run.stderr.strip()[-300:]}"
        return row
    row.update(collect(session, tree))
    return row


def collect(session: Path, tree: Path) -> dict:
    """Killed / survived / other counts and every survivor's place and change."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome, WorkerOutcome

    killed, survivors, other = 0, [], []
    with use_db(str(session), WorkDB.Mode.open) as db:
        for item, result in db.completed_work_items:
            if result.worker_outcome == WorkerOutcome.SKIPPED:
                continue
            m = item.mutations[0]
            where = {"module": str(m.module_path), "line": m.start_pos[0], "operator": m.operator_name,
                     "occurrence": m.occurrence}
            source = (tree / m.module_path).read_text().splitlines()
            where["source"] = source[m.start_pos[0] - 1].strip() if m.start_pos[0] <= len(source) else ""
            where["diff"] = "\n".join(line for line in (result.diff or "").splitlines()
                                      if line[:1] in "+-" and line[:3] not in ("+++", "---"))
            if result.worker_outcome != WorkerOutcome.NORMAL:
                other.append({**where, "outcome": str(result.worker_outcome)})
            elif result.test_outcome == TestOutcome.KILLED:
                killed += 1
            elif result.test_outcome == TestOutcome.SURVIVED:
                survivors.append(where)
            else:
                other.append({**where, "outcome": str(result.test_outcome)})
    ran = killed + len(survivors)
    return {"killed": killed, "survived": len(survivors), "other": other,
            "score": round(killed / ran, 3) if ran else None, "survivors": survivors}


def reason_for(survivor: dict, reasons: list[dict]) -> str | None:
    """A kept survivor's reason: an entry matching its module, operator and mutated source line."""
    for r in reasons:
        if r["module"] == survivor["module"] and r.get("operator", survivor["operator"]) == survivor["operator"] \
                and r["source"].strip() == survivor["source"]:
            return r["reason"]
    return None


def report(rows: dict, meta: dict, before: dict | None = None) -> str:
    reasons = yaml.safe_load(REASONS.read_text()) if REASONS.exists() else []
    lines = ["# Mutation testing (benchmarks/mutation.py)", "",
             f"cosmic-ray {meta['cosmic_ray']} on commit {meta['commit'][:10]} (tests of {meta['tests_commit'][:10]}), "
             f"{meta['date']}; a seeded sample of "
             f"{meta['sample'] or 'the default number of'} mutants per package (seed {meta['seed']}), one run of the package's fast tests "
             f"each, 2 shared cores (load average at the start {meta['load']}). Score = killed / (killed + survived) "
             "over the sampled mutants; timeouts and crashes are listed apart.", "",
             "| package | mutants | sampled | killed | survived | other | score | score before | tests (s per run) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    old = (before or {}).get("packages", {})
    for name, r in rows.items():
        b = old.get(name, {})
        was = f"{b['score']} ({b['killed']}/{b['killed'] + b['survived']})" if b.get("score") is not None else "-"
        if "error" in r:
            lines.append(f"| {name} | {r.get('mutants', '-')} | {r.get('sampled', '-')} | - | - | - | - | {was} | "
                         f"{r['error']} |")
            continue
        lines.append(f"| {name} | {r['mutants']} | {r['sampled']} | {r['killed']} | {r['survived']} | "
                     f"{len(r['other'])} | {r['score']} | {was} | {r['baseline_s']} |")
    lines += ["", "A sample of n mutants gives a score to within about sqrt(p (1 - p) / n): 0.1 for n = 20, "
              "0.18 for n = 8; smaller differences between packages or runs are noise. A survivor is kept only with "
              "a reason (benchmarks/mutation_reasons.yaml): EQUIVALENT or HOLE."]
    if before:
        lines += ["", f"Score before: the same procedure on commit {before['meta']['commit'][:10]} (code and tests of then; "
                  "its own sample of the same size, drawn by the same rule)."]
    lines += ["", "Tests per package: " + "; ".join(f"{n}: {', '.join(r['tests'])}" for n, r in rows.items()), ""]
    unexplained = 0
    for name, r in rows.items():
        if not r.get("survivors") and not r.get("other"):
            continue
        lines += [f"## {name}: survivors", "", "| where | operator | change | reason |", "| --- | --- | --- | --- |"]
        for s in r.get("survivors", []):
            why = reason_for(s, reasons)
            unexplained += why is None
            change = s["diff"].replace("|", "\\|").replace("\n", " / ")
            lines.append(f"| {s['module']}:{s['line']} | {s['operator'].split('/')[-1]} | `{change}` | "
                         f"{why or 'UNEXPLAINED'} |")
        for s in r.get("other", []):
            lines.append(f"| {s['module']}:{s['line']} | {s['operator'].split('/')[-1]} | ({s['outcome']}) | "
                         "not a survivor: the run timed out or crashed |")
        lines.append("")
    lines.append(f"Unexplained survivors: {unexplained}.")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", default=None,
                    help="mutants per package: N for every package, or name=N,... (0: all; default: PACKAGES)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ref", default="HEAD", help="the commit to mutate (a scratch copy of it)")
    ap.add_argument("--tests-ref", help="take tests/ from this commit instead (the score before a test change)")
    ap.add_argument("--out", type=Path, default=OUT_MD.with_suffix(""), help="report path without suffix")
    ap.add_argument("--packages", default=",".join(PACKAGES), help=f"comma-separated, of {', '.join(PACKAGES)}")
    ap.add_argument("--timeout", type=float, default=120.0, help="s per mutant's test run (at least 5x the baseline)")
    ap.add_argument("--report-only", type=Path, help="rewrite the report from a mutation.json (new reasons)")
    ap.add_argument("--before", type=Path, help="a mutation.json of an earlier commit: its scores beside these")
    args = ap.parse_args()
    out_md, out_json = args.out.with_suffix(".md"), args.out.with_suffix(".json")
    before = json.loads(args.before.read_text()) if args.before else None
    if args.report_only:
        data = json.loads(args.report_only.read_text())
        out_md.write_text(report(data["packages"], data["meta"], before))
        return 0
    names = [n.strip() for n in args.packages.split(",") if n.strip()]
    unknown = sorted(set(names) - set(PACKAGES))
    if unknown:
        ap.error(f"--packages: unknown {', '.join(unknown)}; choose from {', '.join(PACKAGES)}")
    samples = {}
    for part in (args.sample or "").split(","):
        if part.strip():
            key, _, value = part.rpartition("=")
            for name in ([key.strip()] if key else names):
                samples[name] = int(value)
    import cosmic_ray  # noqa: F401  (pip install -c constraints.txt -e '.[mutation]')
    from importlib.metadata import version

    with tempfile.TemporaryDirectory(prefix="cpg-mutation-") as tmp:
        tree = Path(tmp)
        commit = scratch_copy(args.ref, tree)
        if args.tests_ref:  # the same code against the tests of another commit (a "before" score)
            shutil.rmtree(tree / "tests")
            tests_commit = scratch_copy(args.tests_ref, tree, "tests")
        env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(tree / ".numba_cache"))
        meta = {"commit": commit, "tests_commit": tests_commit if args.tests_ref else commit,
                "cosmic_ray": version("cosmic-ray"), "sample": args.sample, "seed": args.seed,
                "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "load": round(os.getloadavg()[0], 2)}
        rows = {}
        for name in names:
            rows[name] = run_package(name, tree, samples.get(name), args.seed, args.timeout, env)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            out_json.write_text(json.dumps({"meta": meta, "packages": rows}, indent=1))  # nothing lost on a crash
            out_md.write_text(report(rows, meta, before))
        shutil.rmtree(tree, ignore_errors=True)
    print(f"wrote {out_md} and {out_json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
