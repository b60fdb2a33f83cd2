"""Job times of the human stage (cpg.protocols.human.combined_run.job_times) from constructed
Snakemake benchmark files: each evolve job by joint, each seed job beside its statistics row."""

import pandas as pd

from cpg.protocols.human.combined_run import job_times


def bench(path, seconds):
    path.write_text(f"s\th:m:s\tmax_rss\n{seconds}\t0:00:01\t100.0\n")
    return str(path)


def test_job_times_match_each_statistics_row_to_its_seed_job(tmp_path):
    evolve = [bench(tmp_path / "hip.tsv", 12.5), bench(tmp_path / "knee.tsv", 30.0)]
    seeds = [bench(tmp_path / "hip_seed1.tsv", 4.0), bench(tmp_path / "knee_seed1.tsv", 6.0),
             bench(tmp_path / "knee_seed2.tsv", 7.0)]
    stats = pd.DataFrame({"joint": ["knee", "hip", "knee"], "seed": [2, 1, 1]})
    evolve_s, with_times = job_times(evolve, seeds, stats)
    assert evolve_s == {"hip": 12.5, "knee": 30.0}
    assert with_times["wall_time_s"].tolist() == [7.0, 4.0, 6.0]


def test_without_statistics_only_the_evolve_jobs_are_timed(tmp_path):
    evolve_s, stats = job_times([bench(tmp_path / "hip.tsv", 1.0)], [], None)
    assert evolve_s == {"hip": 1.0} and stats is None
