"""benchmarks/bench_pipeline.py: the job graph read from Snakemake's log and its critical path.

The log below is Snakemake 9's format (copied from a real run, shortened); the expected chain is
worked out by hand: a -> b (directory output read as a file inside it) -> d, against a -> c -> d.
"""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_pipeline", ROOT / "benchmarks" / "bench_pipeline.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)

LOG = """\
Select jobs to execute...
Execute 2 jobs...

[Tue Dec 22 13:05:09 2026]
localrule a:
    input: data/raw.csv
    output: results/a.csv, results/a_dir
    log: logs/a.log
    jobid: 1
    benchmark: results/benchmarks/a/a.tsv
    reason: Missing output files: results/a.csv
    priority: 50
    resources: tmpdir=/tmp, runtime=10, mem_mb=1000, mem=1 GB, mem_mib=954
Shell command: None
a [    0.42 s] rule b: a line a script logged
[Tue Dec 22 13:05:12 2026]
Finished jobid: 1 (Rule: a)

[Tue Dec 22 13:05:12 2026]
rule b:
    input: results/a_dir/1hz.yaml
    output: results/b.csv
    jobid: 2
    benchmark: results/benchmarks/b/x_1.tsv
    wildcards: x=1
Shell command: None

[Tue Dec 22 13:05:12 2026]
localrule c:
    input: results/a.csv, data/other.csv
    output: results/c.csv
    jobid: 3
    benchmark: results/benchmarks/c/c.tsv
Shell command: None

[Tue Dec 22 13:05:13 2026]
localrule d:
    input: results/b.csv, results/c.csv
    output: results/d.csv
    jobid: 4
Shell command: None
"""


def test_jobs_and_edges_from_log():
    jobs = bench.jobs_from_log(LOG)
    assert sorted(jobs) == [1, 2, 3, 4]
    assert jobs[1]["rule"] == "a" and jobs[1]["outputs"] == ["results/a.csv", "results/a_dir"]
    assert jobs[2]["wildcards"] == "x=1" and jobs[4]["benchmark"] == ""
    # a file inside a directory output depends on that output's job; data files depend on nothing
    assert bench.job_edges(jobs) == {1: set(), 2: {1}, 3: {1}, 4: {2, 3}}


def test_critical_path_is_the_longest_weighted_chain():
    jobs = bench.jobs_from_log(LOG)
    assert bench.critical_path(jobs, {1: 2.0, 2: 5.0, 3: 4.0}) == (7.0, [1, 2, 4])
    assert bench.critical_path(jobs, {1: 2.0, 2: 1.0, 3: 4.0}) == (6.0, [1, 3, 4])
    assert bench.critical_path({}, {}) == (0.0, [])
