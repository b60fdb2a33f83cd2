"""The command line behaves like the tools people know: exit codes, no half files, bounded memory."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pandas as pd

import cpg.sim.stream
from cpg.cli import main
from cpg.commands.common import Progress
from cpg.model.network import load_network
from cpg.sim.kernel import simulate
from child_process import interruptible_child

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "half_centre.yaml"


def run_cli(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_python_dash_m_cpg_is_the_cli(tmp_path):
    out = subprocess.run([sys.executable, "-m", "cpg", "--version"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.startswith("cpg ")
    bad = subprocess.run([sys.executable, "-m", "cpg", "simulate", str(EXAMPLE), "--duration", "1"],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert bad.returncode == 2  # usage: --out is missing
    assert bad.stderr.count("\n") == 1 and "the following arguments are required: --out" in bad.stderr


def test_usage_errors_exit_2_in_one_line(capsys, tmp_path):
    for argv in (["simulate"], ["simulate", str(EXAMPLE), "--duration", "x", "--out", str(tmp_path / "o")],
                 ["nonsense"], ["simulate", str(EXAMPLE), "--duration", "1", "--out", str(tmp_path / "o"),
                                "--no-record", "--mcap", str(tmp_path / "x.mcap")]):
        code, _, err = run_cli(capsys, *argv)
        assert code == 2 and err.count("\n") == 1 and "error:" in err, (argv, err)
    assert not (tmp_path / "o").exists()


def test_runtime_errors_exit_1(capsys, tmp_path):
    bad = tmp_path / "n.yaml"
    bad.write_text(EXAMPLE.read_text().replace("weight: -2000}", "weight: 2000}", 1))
    code, _, err = run_cli(capsys, "simulate", str(bad), "--duration", "1", "--out", str(tmp_path / "o"))
    assert code == 1 and err.count("\n") == 1
    assert "connection 0 (CPG1 -> CPG2): weight 2000 > 0 is excitatory" in err
    assert not (tmp_path / "o").exists()


def test_positive_weights_run_when_the_file_says_so(capsys, tmp_path):
    good = tmp_path / "n.yaml"
    good.write_text("excitatory: true\n" + EXAMPLE.read_text().replace("weight: -2000}", "weight: 5}", 1))
    code, _, err = run_cli(capsys, "simulate", str(good), "--duration", "0.5", "--out", str(tmp_path / "o"), "--no-record")
    assert code == 0, err
    net = load_network(good)
    assert net.weights()[0, 1] == 5.0 and net.to_dict()["excitatory"] is True


def test_a_run_needs_a_few_steps(capsys, tmp_path):
    code, _, err = run_cli(capsys, "simulate", str(EXAMPLE), "--duration", "1e-9", "--out", str(tmp_path / "o"))
    assert code == 2 and "--duration 1e-09 s is 1 step(s) of h = 0.002 s" in err and "at least 10 steps" in err


def test_unstable_step_is_refused_before_running(capsys, tmp_path):
    bad = tmp_path / "n.yaml"
    bad.write_text(EXAMPLE.read_text().replace("h: 0.002", "h: 0.5"))
    code, _, err = run_cli(capsys, "simulate", str(bad), "--duration", "10", "--out", str(tmp_path / "o"))
    assert code == 1 and err.count("\n") == 1
    assert "neuron 'CPG1': h*(b + ginc) = 10.01 is not below RK4's stability limit 2.785" in err


def test_huge_run_with_recordings_is_refused_with_an_estimate(capsys, tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the simulation started before the estimate refused it")

    monkeypatch.setattr("cpg.commands.simulate.stream_simulation", refuse)  # refused before any step, not "fast"
    code, _, err = run_cli(capsys, "simulate", str(EXAMPLE), "--duration", "1e6", "--out", str(tmp_path / "o"), "--traces")
    assert code == 2 and err.count("\n") == 1
    assert "500000001 steps of 2 neurons: the recordings would need about" in err and "GiB" in err
    assert "--no-record" in err
    assert not (tmp_path / "o").exists()


def test_tiny_h_is_refused_not_killed_for_memory(capsys, tmp_path, monkeypatch):
    bad = tmp_path / "n.yaml"
    bad.write_text(EXAMPLE.read_text().replace("h: 0.002", "h: 1.0e-12"))
    code, _, err = run_cli(capsys, "simulate", str(bad), "--duration", "10", "--out", str(tmp_path / "o"), "--no-record")
    assert code == 2 and "is 10000000000001 steps of h = 1e-12 s" in err and "would run for days" in err
    bad.write_text(EXAMPLE.read_text().replace("h: 0.002", "h: 1.0e-8"))
    import collections
    import cpg.commands.simulate as command

    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(command.shutil, "disk_usage", lambda p: usage(2**40, 2**40 - 50 * 2**30, 50 * 2**30))
    code, _, err = run_cli(capsys, "simulate", str(bad), "--duration", "10", "--out", str(tmp_path / "o"), "--traces",
                           "--no-record")
    assert code == 1 and "traces.csv of 1000000001 steps would take up to" in err and "free" in err
    assert not (tmp_path / "o").exists()


def test_outputs_match_the_kernel_with_one_float_format(capsys, tmp_path):
    code, out, err = run_cli(capsys, "simulate", str(EXAMPLE), "--duration", "3", "--out", str(tmp_path / "o"),
                             "--traces", "--no-record")
    assert code == 0, err
    ref = simulate(load_network(EXAMPLE), 3.0, traces=True)
    spikes = pd.read_csv(tmp_path / "o" / "spikes.csv")
    steps, neurons = ref.spikes(0)
    names = load_network(EXAMPLE).names
    assert spikes["step"].tolist() == steps.tolist() and spikes["neuron"].tolist() == [names[i] for i in neurons]
    assert spikes["time_s"].to_numpy().tobytes() == (steps * 0.002).tobytes()
    traces = pd.read_csv(tmp_path / "o" / "traces.csv")
    assert traces["v_CPG2"].to_numpy().tobytes() == ref.v[0, :, 1].tobytes()
    assert sorted(os.listdir(tmp_path / "o")) == ["spikes.csv", "traces.csv"]
    assert "spikes of 2 neurons in 1501 steps" in out


def test_recordings_by_default_inside_out(capsys, tmp_path):
    code, out, err = run_cli(capsys, "simulate", str(EXAMPLE), "--duration", "0.5", "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert sorted(os.listdir(tmp_path / "o")) == ["simulate.mcap", "simulate.rrd", "spikes.csv"]


def test_streaming_keeps_memory_fixed(tmp_path, monkeypatch, capsys):
    """Peak memory does not grow with the run: 6x the steps (30k with traces, 1 MB of arrays if held) add
    less than a tenth of that (chunks of 500 steps are written and dropped)."""
    monkeypatch.setattr(cpg.sim.stream.stream_simulation, "__kwdefaults__", {"traces": False, "chunk_steps": 500,
                                                                             "progress": None})
    main(["simulate", str(EXAMPLE), "--duration", "1", "--out", str(tmp_path / "warm"), "--no-record"])  # compile

    def peak(duration: str) -> int:
        tracemalloc.start()
        code = main(["simulate", str(EXAMPLE), "--duration", duration, "--out", str(tmp_path / duration), "--traces",
                     "--no-record"])
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert code == 0
        return top

    short, long = peak("10"), peak("60")
    held = 30001 * 2 * 17  # raster + v + g of the long run
    assert long - short < held / 10, (short, long)
    assert sum(1 for _ in open(tmp_path / "60" / "traces.csv")) == 30002
    capsys.readouterr()


def test_progress_bar_appears_on_long_runs_only():
    class Clock:
        now = 0.0

    stream = io.StringIO()
    bar = Progress(100, "run", stream=stream, enabled=True, delay_s=2.0, interval_s=0.0)
    bar._time = lambda: Clock.now
    bar.start = 0.0
    bar(10)
    assert stream.getvalue() == ""  # the first seconds: silent
    Clock.now = 3.0
    bar(50)
    assert "run [###############---------------]  50.0 % 3 s left" in stream.getvalue()
    bar.close()
    assert stream.getvalue().endswith("\r")
    quiet = io.StringIO()
    Progress(100, "run", stream=quiet)(100)  # not a terminal: nothing
    assert quiet.getvalue() == ""


def test_ctrl_c_exits_130_with_one_line_and_no_half_file(tmp_path):
    out = tmp_path / "o"
    with interruptible_child([sys.executable, "-m", "cpg", "simulate", str(EXAMPLE), "--duration", "5e4", "--out",
                              str(out), "--traces", "--no-record"], stderr=subprocess.PIPE, stdout=subprocess.PIPE,
                             text=True) as proc:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (out.exists() and any(out.iterdir())):
            time.sleep(0.05)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err
    assert not out.exists()  # the temporary files are gone, and the --out this run made (cpg.cli)


def test_a_failing_recording_leaves_no_csv_behind(capsys, tmp_path, monkeypatch):
    import cpg.record
    from cpg.errors import UserError

    def broken(*args, **kwargs):
        raise UserError("disk full (simulated)")

    monkeypatch.setattr(cpg.record, "record_simulation", broken)
    code, _, err = run_cli(capsys, "simulate", str(EXAMPLE), "--duration", "0.5", "--out", str(tmp_path / "o"), "--traces")
    assert code == 1 and "disk full (simulated)" in err
    assert not (tmp_path / "o").exists()  # no CSV, and the empty --out the run made is removed too


def test_recording_paths_must_differ(capsys, tmp_path):
    same = tmp_path / "x.rec"
    code, _, err = run_cli(capsys, "simulate", str(EXAMPLE), "--duration", "0.5", "--out", str(tmp_path / "o"),
                           "--mcap", str(same), "--rrd", str(same))
    assert code == 2 and "--mcap and --rrd name the same file" in err
