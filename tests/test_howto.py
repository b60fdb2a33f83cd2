"""Every command of docs/howto.md runs (issue 26 item 4): Snakemake lines as dry runs, the rest for real.

The page's `cpg` lines name pipeline results (results/human/combined.yaml); where the pipeline has
not run (a fresh clone), the test's stored controller stands in, and out/ becomes a temporary
folder, so the commands are the page's own but for those two paths."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "howto.md"
STAND_INS = {"results/human/combined.yaml": "tests/data/firmware/human_combined_controller.yaml"}


def commands() -> list[str]:
    blocks = re.findall(r"```sh\n(.*?)```", PAGE.read_text(), re.S)
    return [line.strip() for block in blocks for line in block.splitlines() if line.strip()]


def test_the_page_has_commands_of_every_kind():
    kinds = {shlex.split(c)[0] for c in commands()}
    assert kinds == {".venv/bin/snakemake", ".venv/bin/cpg", ".venv/bin/python", "mkdir"}, kinds
    for path in re.findall(r"`((?:docs|config|profiles|tests)/[\w./-]+)`", PAGE.read_text()):
        assert (ROOT / path).exists(), f"docs/howto.md names {path}, which does not exist"


@pytest.mark.parametrize("line", [c for c in commands() if "snakemake" in c.split()[0]])
def test_snakemake_lines_plan_their_jobs(line):
    argv = [str(Path(sys.executable).with_name("snakemake"))] + shlex.split(line)[1:] + ["-n", "--quiet", "rules"]
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{line}\n{(done.stdout + done.stderr)[-2000:]}"


def test_cpg_lines_run_in_order(tmp_path):
    """The page's cpg recipe, one command after the other, as a user would type it."""
    bin_dir = Path(sys.executable).parent
    for line in (c for c in commands() if not c.split()[0].endswith("snakemake")):
        words = shlex.split(line)
        argv = [words[0] if words[0] == "mkdir" else str(bin_dir / Path(words[0]).name)]
        for word in words[1:]:
            if word in STAND_INS and not (ROOT / word).is_file():
                word = str(ROOT / STAND_INS[word])
            argv.append(str(tmp_path / word) if word == "out" or word.startswith("out/") else word)
        done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, f"{line}\n{(done.stdout + done.stderr)[-2000:]}"
    compared = tmp_path / "out" / "howto_cpg" / "compare"
    assert (compared / "compare.json").is_file() and (compared / "fig_compare.png").is_file()


def test_no_doc_gives_a_target_after_configfile():
    """`--configfile` takes every word after it: a target there is read as a config file (docs/physics.md had one)."""
    wrong = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for line in page.read_text().splitlines():
            words = shlex.split(line.split("#")[0]) if "snakemake" in line and "--configfile" in line else []
            if not words or not words[0].endswith("snakemake"):
                continue
            after = words[words.index("--configfile") + 1:]
            for word in after:
                if word.startswith("-"):
                    break
                if not word.endswith((".yaml", ".yml", ".json")):
                    wrong.append(f"{page.name}: {line.strip()}")
    assert not wrong, wrong
