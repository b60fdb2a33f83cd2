"""What the workflow shows its user: rule docstrings in --list-rules, progress lines on the console,
logs kept per run, and a config README that describes every key."""

from __future__ import annotations

import io
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import yaml

from cpg.pipeline import run_log_path, setup

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))


def test_every_rule_has_a_docstring_in_list_rules():
    out = subprocess.run([SNAKEMAKE, "--list-rules"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    listed = [line for line in out.stdout.splitlines() if re.match(r"^\w+", line)]
    declared = set(re.findall(r"^rule (\w+):", "\n".join(p.read_text() for p in [ROOT / "Snakefile",
                                                                                  *(ROOT / "workflow" / "rules").glob("*.smk")]), re.M))
    names = {line.split(" ", 1)[0] for line in listed}
    assert names == declared
    bare = [line for line in listed if not re.match(r"^\w+ \(.+\)$", line)]
    assert bare == [], f"rules without a docstring: {bare}"


def fake_job(tmp_path: Path, rule="stage2_phase_sweep", **wildcards):
    log = tmp_path / "logs" / "stage2_phase" / "sweep.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    return SimpleNamespace(log=[str(log)], threads=1, rule=rule, wildcards=wildcards), log


def test_progress_goes_to_the_log_its_run_copy_and_the_console(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("CPG_RUN_ID", "run-a")
    saved = sys.stdout, sys.stderr
    console = io.StringIO()
    try:
        smk, log_path = fake_job(Path("."), sweep="phase_1hz")
        log = setup(smk, console=console)
        log("target 1/3: fitness 0.5 after 2 generations")
        log("detail only for the log", console_too=False)
        print("a plain print")
    finally:
        sys.stdout, sys.stderr = saved
    copy = tmp_path / "logs" / "runs" / "run-a" / "stage2_phase" / "sweep.log"
    assert copy == tmp_path / run_log_path(log_path)
    for text in (log_path.read_text(), copy.read_text()):
        assert "target 1/3" in text and "detail only for the log" in text and "a plain print" in text
    lines = console.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stage2_phase_sweep[sweep=phase_1hz] [")
    assert lines[0].endswith("target 1/3: fitness 0.5 after 2 generations")


def test_the_next_run_keeps_the_previous_runs_log(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    saved = sys.stdout, sys.stderr
    try:
        for run in ("run-a", "run-b"):
            monkeypatch.setenv("CPG_RUN_ID", run)
            smk, _ = fake_job(Path("."))
            setup(smk, console=io.StringIO())(f"this is {run}")
            sys.stdout.flush()
    finally:
        sys.stdout, sys.stderr = saved
    runs = tmp_path / "logs" / "runs"
    assert "this is run-a" in (runs / "run-a" / "stage2_phase" / "sweep.log").read_text()
    assert "this is run-b" in (runs / "run-b" / "stage2_phase" / "sweep.log").read_text()
    assert "run-a" not in (tmp_path / "logs" / "stage2_phase" / "sweep.log").read_text()  # the rule's log: latest run


def keys(tree, prefix=""):
    """Dotted paths of every key in the config."""
    for key, value in tree.items():
        path = f"{prefix}{key}"
        yield path
        if isinstance(value, dict):
            yield from keys(value, path + ".")


def pattern(documented: str) -> re.Pattern:
    """README notation: ``<name>`` any one key, a leading ``*.`` any section, a trailing ``.*`` any entry."""
    text = re.escape(documented).replace(re.escape("<name>"), r"[^.]+")
    if text.startswith(r"\*\."):
        text = r"(?:.+\.)?" + text[4:]
    if text.endswith(r"\.\*"):
        text = text[:-4] + r"\.[^.]+"
    return re.compile(text + "$")


def test_pattern_notation():
    assert pattern("*.ga.population").match("human.refine.ga.population")
    assert pattern("stage2.sweeps.<name>.phases_deg").match("stage2.sweeps.phases_at_1hz.phases_deg")
    assert pattern("stage1.bounds.*").match("stage1.bounds.vthresh")
    assert not pattern("stage1.bounds.*").match("stage1.bounds")
    assert not pattern("stage1.ga").match("stage1.gap")


def test_config_readme_describes_every_key():
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    readme = (ROOT / "config" / "README.md").read_text()
    documented = re.findall(r"^\| `([^`]+)` \|", readme, re.M)
    patterns = {d: pattern(d) for d in documented}
    every = list(keys(config))
    missing = [k for k in every if not any(p.match(k) for p in patterns.values())]
    assert missing == [], f"config/README.md does not describe: {missing}"
    stale = [d for d, p in patterns.items() if not any(p.match(k) for k in every)]
    assert stale == [], f"config/README.md describes keys the config does not have: {stale}"
