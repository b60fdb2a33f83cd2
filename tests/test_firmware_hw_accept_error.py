"""`cpg hw run --mode cpg` and `cpg hw virtual` export the on-chip CPG like `cpg firmware export`:
a core format further than the tolerance (1 deg) from float64 is refused, and `--accept-error`
builds it anyway (issue 27). The human controller's float32 build is 3.2 deg off over 60 s
(docs/firmware.md), so it is the case at hand; the virtual robot runs on the host."""

from __future__ import annotations

import json
from pathlib import Path

from cpg.cli import main

ROOT = Path(__file__).resolve().parents[1]
HUMAN = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"


def _run(tmp_path: Path, out: str, *extra: str) -> list[str]:
    return ["hw", "run", "--port", "virtual", "--mode", "cpg", str(HUMAN), "--duration", "1",
            "--core-format", "float32", "--out", str(tmp_path / out), *extra]


def test_hw_run_refuses_a_core_format_off_float64_unless_accept_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("CPG_VIRTUAL_BUILD", str(tmp_path / "virtual"))
    monkeypatch.setenv("CPG_FIRMWARE_CACHE", str(tmp_path / "cache"))
    assert main(_run(tmp_path, "refused")) == 1
    err = capsys.readouterr().err.strip()
    last = err.splitlines()[-1]  # (a line before it may say that --core-format is now --number-format)
    assert "float32 firmware of 'human_combined' is 3.2 deg off float64" in last and "--accept-error" in last
    assert sum("error" in line for line in err.splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "refused" / "run.mcap").exists()

    assert main(_run(tmp_path, "accepted", "--accept-error")) == 0
    run = json.loads((tmp_path / "accepted" / "run.json").read_text())
    assert run["mode"] == "cpg" and (tmp_path / "accepted" / "run.mcap").exists()


def test_accept_error_is_documented_on_both_commands(capsys):
    for command in ("run", "virtual"):
        try:
            main(["hw", command, "--help"])
        except SystemExit:
            pass
        text = " ".join(capsys.readouterr().out.split())
        assert "--accept-error" in text and "further than the export's tolerance (1 deg) from float64" in text
