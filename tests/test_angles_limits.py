"""`cpg angles` under `cpg simulate`'s work limits: a run that would take days or more memory than the
machine has is refused before any work; without recordings any duration runs in fixed memory
(chunks stream to disk, bit-identical to one run); Ctrl-C ends a long run with 130 and no files."""

import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pytest

from child_process import interruptible_child
from cpg.cli import main

CONTROLLER = Path(__file__).resolve().parent / "data" / "firmware" / "half_centre_controller.yaml"


@pytest.mark.parametrize("duration,record,message", [
    ("1e12", [], "more than 1e+10 would run for days"),          # `cpg simulate` refuses the same
    ("1e12", ["--no-record"], "more than 1e+10 would run for days"),
    ("1e7", [], "recording the run needs about"),                 # 5e9 updates held for the recording
])
def test_runs_beyond_the_limits_are_refused_before_any_work(duration, record, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["angles", str(CONTROLLER), "--duration", duration, "--out", str(out), *record]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and f"--duration {float(duration)!r}" in err and len(err.splitlines()) == 1
    assert not out.exists()


def _peak_bytes(tmp_path, duration: str) -> int:
    tracemalloc.start()
    try:
        assert main(["angles", str(CONTROLLER), "--duration", duration, "--out", str(tmp_path / duration),
                     "--no-record"]) == 0
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_without_recordings_memory_does_not_grow_with_the_duration(tmp_path, monkeypatch, capsys):
    import cpg.commands.angles as angles

    monkeypatch.setattr(angles, "CHUNK_TICKS", 50)
    main(["angles", str(CONTROLLER), "--duration", "1", "--out", str(tmp_path / "warm"), "--no-record"])  # compile
    short, long = _peak_bytes(tmp_path, "20"), _peak_bytes(tmp_path, "200")  # 1000 and 10000 ticks
    assert long < 1.5 * short, (short, long)  # the chunks are written and dropped, not kept
    # the streamed CSVs are the ones a single run writes
    monkeypatch.setattr(angles, "CHUNK_TICKS", 10**9)
    assert main(["angles", str(CONTROLLER), "--duration", "20", "--out", str(tmp_path / "one"), "--no-record"]) == 0
    for name in ("angles.csv", "spikes.csv"):
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "20" / name).read_bytes()


def test_ctrl_c_ends_a_long_run_with_130_and_no_files(tmp_path):
    out = tmp_path / "out"
    with interruptible_child([sys.executable, "-m", "cpg", "angles", str(CONTROLLER), "--duration", "1e6",
                              "--no-record", "--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.PIPE,
                             text=True) as proc:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (out.exists() and any(out.iterdir())):
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)  # generous: the loop checks between chunks of 500 ticks
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists()  # no file, and the --out this run made is removed (cpg.cli)
