"""Recording files: atomic writes (no half file after an error or Ctrl-C), truncated MCAP, .rrd equality."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.model.network import Connection, Network, Neuron
from cpg.record import Recorder, read_mcap, record_simulation, rrd_differences, rrd_equal, run_metadata
from cpg.sim.kernel import simulate
from child_process import interruptible_child

HCO_NEURON = dict(vthresh=0.4, a=10.0, b=20.0, ginc=0.015, d=-25.94, tau=1.63)
HCO = Network(
    neurons=(Neuron("CPG1", **HCO_NEURON), Neuron("CPG2", **HCO_NEURON)),
    connections=(Connection("CPG1", "CPG2", -2000.0), Connection("CPG2", "CPG1", -2000.0)),
    name="hco_table04",
)


@pytest.fixture(autouse=True)
def pinned_time(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")


def log_some(rec, n=200):
    t = np.arange(n) * 0.002
    rec.log_traces(t, np.sin(t)[:, None] * [1.0, 2.0], np.cos(t)[:, None] * [1.0, 2.0], ["a", "b"])


def test_nothing_appears_under_the_final_name_before_close(tmp_path):
    rec = Recorder(tmp_path / "r.mcap", tmp_path / "r.rrd", metadata=run_metadata("t"))
    log_some(rec)
    assert not (tmp_path / "r.mcap").exists() and not (tmp_path / "r.rrd").exists()
    rec.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.mcap", "r.rrd"]  # temporaries renamed, none left
    assert len(read_mcap(tmp_path / "r.mcap").traces.t) == 200


@pytest.mark.parametrize("error", [KeyboardInterrupt, RuntimeError])
def test_an_error_inside_the_recorder_leaves_no_file_and_keeps_the_old_one(tmp_path, error):
    with Recorder(tmp_path / "r.mcap", tmp_path / "r.rrd", metadata=run_metadata("t")) as rec:
        log_some(rec, 50)
    before = (tmp_path / "r.mcap").read_bytes(), (tmp_path / "r.rrd").read_bytes()
    with pytest.raises(error):
        with Recorder(tmp_path / "r.mcap", tmp_path / "r.rrd", metadata=run_metadata("t")) as rec:
            log_some(rec, 500)
            raise error()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.mcap", "r.rrd"]
    assert ((tmp_path / "r.mcap").read_bytes(), (tmp_path / "r.rrd").read_bytes()) == before


def test_ctrl_c_during_a_recording_leaves_no_half_file(tmp_path):
    """A real SIGINT from outside, while the child is logging batch after batch."""
    script = textwrap.dedent(f"""
        import sys, numpy as np
        from cpg.record import Recorder, run_metadata
        t = np.arange(500) * 0.002
        with Recorder({str(tmp_path / 'r.mcap')!r}, {str(tmp_path / 'r.rrd')!r}, metadata=run_metadata("t")) as rec:
            for k in range(100000):
                rec.log_traces(t + k, np.ones((500, 2)), np.ones((500, 2)), ["a", "b"])
                if k == 2:
                    print("logging", flush=True)
    """)
    with interruptible_child([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True) as child:
        assert child.stdout.readline().strip() == "logging"
        assert any(tmp_path.iterdir())  # the temporaries exist while it writes
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    assert child.returncode != 0 and "KeyboardInterrupt" in err
    assert list(tmp_path.iterdir()) == []


def test_a_truncated_mcap_says_what_is_missing(tmp_path):
    with Recorder(tmp_path / "r.mcap", metadata=run_metadata("t")) as rec:
        log_some(rec, 2000)
    data = (tmp_path / "r.mcap").read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(UserError) as info:
        read_mcap(tmp_path / "cut.mcap")
    message = str(info.value)
    assert "\n" not in message and "cut.mcap" in message
    assert f"truncated after {len(data) * 2 // 3} bytes" in message
    assert "missing the end of the data section and the summary and footer" in message
    assert "on /sim/neurons/v" in message  # what it still holds, by topic


def record_hco(directory: Path, *, perturb: float = 0.0) -> Path:
    result = simulate(HCO, 2.0, traces=True)
    if perturb:
        result.v[0, 100, 1] += perturb
    directory.mkdir()
    meta = run_metadata("half_centre", seed=1)
    meta["git_commit"] = meta["git_dirty"] = "fixed"  # other work in the checkout must not change the metadata
    record_simulation(result, HCO, directory / "hco.mcap", directory / "hco.rrd", metadata=meta)
    return directory / "hco.rrd"


def test_two_identical_runs_give_equal_rrd_and_a_changed_one_differs(tmp_path):
    a, b = record_hco(tmp_path / "a"), record_hco(tmp_path / "b")
    assert a.read_bytes() != b.read_bytes()  # rerun's row ids differ: byte comparison cannot decide
    assert rrd_equal(a, b) and rrd_differences(a, b) == []
    assert (tmp_path / "a" / "hco.mcap").read_bytes() == (tmp_path / "b" / "hco.mcap").read_bytes()
    c = record_hco(tmp_path / "c", perturb=1e-9)
    diffs = rrd_differences(a, c)
    assert not rrd_equal(a, c)
    assert len(diffs) == 1 and diffs[0].startswith("/sim/neurons/v: 1 row(s) only in")


def test_rrd_comparison_command_and_bad_files(tmp_path):
    a, b = record_hco(tmp_path / "a"), record_hco(tmp_path / "b")
    same = subprocess.run([sys.executable, "-m", "cpg.record.compare", str(a), str(b)], capture_output=True, text=True)
    assert same.returncode == 0 and same.stdout.startswith("equal:")
    (tmp_path / "junk.rrd").write_bytes(b"not a recording")
    bad = subprocess.run([sys.executable, "-m", "cpg.record.compare", str(a), str(tmp_path / "junk.rrd")],
                         capture_output=True, text=True)
    assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and "junk.rrd" in bad.stderr
