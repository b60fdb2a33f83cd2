"""The SLURM profile on a real one-node cluster: same outputs as a local run, seed jobs grouped.

tests/cluster/start_slurm.sh starts munged, MariaDB, slurmdbd, slurmctld and slurmd on this
machine (Debian packages from tools/system-packages.txt); a small statistics configuration then
runs twice, in two scratch copies of the workflow: once locally and once through
`snakemake --profile profiles/slurm`. Every output must match byte for byte, and SLURM's own
accounting must show one job per group of seeds rather than one per seed.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CLUSTER_SCRIPTS = ROOT / "tests" / "cluster"
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
WORKFLOW_FILES = ["Snakefile", "workflow", "config", "profiles", "data"]

# A statistics run small enough for CI: 2 stage seeds (stages 1 and 2 on two frequencies) and
# 1 human seed per joint, each GA a few generations of a small population.
SMALL_GA = {"population": 24}
STAGE_SEEDS = 2
HUMAN_SEEDS = [1]
TEST_CONFIG = {
    "stage1": {"frequencies_hz": [1.0, 2.0], "extra_frequencies_hz": [], "max_generations": 2,
               "statistics_seeds": STAGE_SEEDS, "ga": dict(SMALL_GA)},
    "stage2": {"max_generations": 2, "ga": dict(SMALL_GA),
               "sweeps": {name: {"frequencies_hz": [1.0], "phases_deg": [90]}
                          for name in yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["stage2"]["sweeps"]}},
    "human": {"max_generations": 2, "ga": dict(SMALL_GA), "statistics_seeds": HUMAN_SEEDS,
              "refine": {"max_generations": 2, "restarts": 1}},
    "canonical": {"frequencies_hz": [1.0]},  # the dry run wants every stage's frequencies on the grid
}
TARGETS = ["results/statistics/stage1.csv", "results/statistics/stage2.csv", "results/human/statistics.csv"]



def as_root(euid: int | None = None, sudo_ok=None) -> list[str]:
    """How to run tests/cluster/*.sh as root here: directly (root) or through passwordless sudo.

    The daemons (munged, MariaDB, slurmdbd, slurmctld, slurmd) must run as root; like
    tools/install_system_packages.sh, a non-root user gets them through sudo. Where neither works
    the test fails, loudly, with the command that would make it run: a cluster test that silently
    skips on every developer machine tests nothing.
    """
    euid = os.geteuid() if euid is None else euid
    if euid == 0:
        return []
    if sudo_ok is None:
        sudo_ok = lambda: shutil.which("sudo") is not None and subprocess.run(  # noqa: E731
            ["sudo", "-n", "true"], capture_output=True, timeout=30).returncode == 0
    if sudo_ok():
        return ["sudo", "-n", "--preserve-env=CPG_SLURM_DIR"]
    pytest.fail("the test SLURM cluster needs root: run the tests as root, allow passwordless sudo for "
                f"tests/cluster/start_slurm.sh, or start it yourself (sudo bash {CLUSTER_SCRIPTS}/start_slurm.sh DIR) "
                "and deselect this test (pytest --deselect tests/test_cluster.py::test_slurm_profile_matches_local_run)",
                pytrace=False)


def test_as_root_picks_root_sudo_or_fails_loudly():
    assert as_root(0) == []
    assert as_root(1000, lambda: True)[:2] == ["sudo", "-n"]
    with pytest.raises(pytest.fail.Exception, match="needs root: run the tests as root, allow passwordless sudo"):
        as_root(1000, lambda: False)


def scratch_workflow(path: Path) -> Path:
    """A copy of the workflow (not of the library: cpg comes from this checkout via PYTHONPATH)."""
    path.mkdir(parents=True)
    for name in WORKFLOW_FILES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, path / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, path / name)
    (path / "test_config.yaml").write_text(yaml.safe_dump(TEST_CONFIG))
    return path


def start(cmd: list[str], cwd: Path, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(proc: subprocess.Popen, timeout: float) -> None:
    try:
        output, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        output, _ = proc.communicate()
        pytest.fail(f"{' '.join(proc.args)} timed out after {timeout} s:\n{output[-4000:]}")
    assert proc.returncode == 0, f"{' '.join(proc.args)} failed:\n{output[-6000:]}"


def comparable_outputs(workdir: Path) -> dict[str, bytes]:
    """Every result file's bytes (job times live only in results/benchmarks/, Snakemake's benchmark files)."""
    return {path.relative_to(workdir).as_posix(): path.read_bytes() for path in sorted((workdir / "results").rglob("*"))
            if path.is_file() and not path.relative_to(workdir).as_posix().startswith("results/benchmarks/")}


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    """A running one-node cluster; its environment (SLURM_CONF) for the commands that use it."""
    state = tmp_path_factory.mktemp("slurm")
    env = dict(os.environ, CPG_SLURM_DIR=str(state))
    root = as_root()
    started = subprocess.run([*root, "bash", str(CLUSTER_SCRIPTS / "start_slurm.sh"), str(state)], env=env,
                             capture_output=True, text=True, timeout=300)
    try:
        assert started.returncode == 0, f"start_slurm.sh failed:\n{started.stdout[-3000:]}\n{started.stderr[-3000:]}"
        yield dict(env, SLURM_CONF=str(state / "slurm.conf"))
    finally:
        subprocess.run([*root, "bash", str(CLUSTER_SCRIPTS / "stop_slurm.sh"), str(state)], env=env,
                       capture_output=True, text=True, timeout=120)


def test_slurm_profile_matches_local_run(slurm, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cluster_env = dict(slurm, PYTHONPATH=str(ROOT))
    local, cluster = scratch_workflow(tmp_path / "local"), scratch_workflow(tmp_path / "cluster")
    submitted_before = sacct_jobs(cluster_env)
    # both at once: the local run computes while the cluster run waits on the scheduler;
    # --cores 2 = the node's CPUs, so a group of seeds asks for no more than the node has
    local_run = start([*SNAKEMAKE, *TARGETS, "--cores", "2", "--configfile", "test_config.yaml"], local, env)
    cluster_run = start([*SNAKEMAKE, *TARGETS, "--profile", "profiles/slurm", "--cores", "2", "--configfile",
                         "test_config.yaml", "--slurm-init-seconds-before-status-checks", "2"], cluster, cluster_env)
    try:
        finish(local_run, timeout=900)
        finish(cluster_run, timeout=900)
    finally:
        for proc in (local_run, cluster_run):
            if proc.poll() is None:
                proc.kill()
                proc.wait()

    local_files, cluster_files = comparable_outputs(local), comparable_outputs(cluster)
    per_seed = [f"results/statistics/seed_{s}/stage{n}.csv" for s in range(STAGE_SEEDS) for n in (1, 2)]
    per_seed += [f"results/human/statistics/{j}_seed{s}.json" for j in ("hip", "knee") for s in HUMAN_SEEDS]
    assert set(per_seed + TARGETS) <= set(local_files)
    assert sorted(cluster_files) == sorted(local_files)
    differing = [name for name in local_files if local_files[name] != cluster_files[name]]
    assert not differing, f"cluster outputs differ from the local run: {differing}"

    # every job went through SLURM, and the seed jobs as groups of at most 10 (profiles/slurm)
    jobs = {job: state for job, state in sacct_jobs(cluster_env).items() if job not in submitted_before}
    # gait_ingest alone; the two statistics aggregations are local rules (run beside Snakemake)
    expected = 1 + math.ceil(STAGE_SEEDS / 10) + math.ceil(2 * len(HUMAN_SEEDS) / 10)
    snakemake_jobs = 1 + STAGE_SEEDS + 2 * len(HUMAN_SEEDS)
    # a group is submitted with the members that are ready together; on a loaded machine one member
    # can become ready a scheduling round later and travel in a second job (seen once in a CI rehearsal)
    assert expected <= len(jobs) <= expected + 1 < snakemake_jobs, f"SLURM jobs {jobs}, expected {expected}"
    assert all(state == "COMPLETED" for state in jobs.values()), jobs


def sacct_jobs(env: dict[str, str]) -> dict[str, str]:
    """Job id -> state of every job in the cluster's accounting database."""
    out = subprocess.run(["sacct", "-X", "-n", "-P", "-a", "-S", "2000-01-01", "-o", "JobIDRaw,JobName,State"], env=env,
                         capture_output=True, text=True, check=True, timeout=30).stdout
    rows = [line.split("|", 2) for line in out.splitlines() if line.strip()]
    return {job: state for job, name, state in rows if name != "cpg-smoke"}  # the start script's smoke job
