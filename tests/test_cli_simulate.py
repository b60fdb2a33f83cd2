"""`cpg simulate` on the issue's example network: CSV layout, round trips, recordings."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.cli import main
from cpg.model.network import load_network
from cpg.sim.kernel import simulate

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "half_centre.yaml"


def test_spikes_and_traces_csv_match_the_simulation(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", str(EXAMPLE), "--duration", "3", "--out", str(out), "--traces"]) == 0
    assert "spikes" in capsys.readouterr().out
    net = load_network(EXAMPLE)
    ref = simulate(net, 3.0, traces=True)
    spikes = pd.read_csv(out / "spikes.csv")
    assert list(spikes.columns) == ["step", "time_s", "neuron"]
    steps, neurons = ref.spikes(0)
    np.testing.assert_array_equal(spikes.step, steps)
    np.testing.assert_array_equal(spikes.neuron, np.array(net.names)[neurons])  # the neuron's name, as in the file
    np.testing.assert_allclose(spikes.time_s, spikes.step * 0.002, atol=1e-9)
    assert set(spikes.neuron) == {"CPG1", "CPG2"}  # both halves of the oscillator fire
    traces = pd.read_csv(out / "traces.csv")
    assert list(traces.columns) == ["step", "time_s", "v_CPG1", "g_CPG1", "v_CPG2", "g_CPG2"]
    assert len(traces) == 1501  # 0 .. 3 s inclusive
    # written with 17 significant digits: the floats come back bit for bit
    np.testing.assert_array_equal(traces.v_CPG2, ref.v[0, :, 1])
    np.testing.assert_array_equal(traces.g_CPG1, ref.g[0, :, 0])


def test_without_traces_only_spikes_are_written(tmp_path, capsys):
    assert main(["simulate", str(EXAMPLE), "--duration", "0.5", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "spikes.csv").exists() and not (tmp_path / "traces.csv").exists()


def test_recordings_hold_the_same_spikes(tmp_path, capsys):
    from cpg.record import read_mcap

    mcap = tmp_path / "run.mcap"
    rrd = tmp_path / "run.rrd"
    assert main(["simulate", str(EXAMPLE), "--duration", "2", "--out", str(tmp_path), "--mcap", str(mcap), "--rrd", str(rrd)]) == 0
    rec = read_mcap(mcap)
    spikes = pd.read_csv(tmp_path / "spikes.csv")
    np.testing.assert_array_equal(np.array(rec.spikes.names)[rec.spikes.neurons], spikes.neuron)
    np.testing.assert_allclose(rec.spikes.times, spikes.step * 0.002, rtol=0, atol=1e-12)
    assert rec.spikes.names == ["CPG1", "CPG2"] and rec.metadata["stage"] == "simulate"
    assert rec.traces is None  # membrane traces only with --traces (they were most of a long run's time)
    assert rrd.stat().st_size > 0
    traced = tmp_path / "traced"
    assert main(["simulate", str(EXAMPLE), "--duration", "2", "--out", str(traced), "--traces"]) == 0
    rec = read_mcap(traced / "simulate.mcap")
    assert rec.traces is not None and rec.traces.v.shape == (1001, 2)
    np.testing.assert_array_equal(rec.traces.v[:, 1], pd.read_csv(traced / "traces.csv").v_CPG2)


def test_console_script_runs_the_example_and_lists_the_command(tmp_path):
    cpg_bin = Path(sys.executable).with_name("cpg")
    help_text = subprocess.run([cpg_bin, "--help"], capture_output=True, text=True, check=True).stdout
    assert "simulate" in help_text
    done = subprocess.run(
        [cpg_bin, "simulate", EXAMPLE, "--duration", "1", "--out", tmp_path], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    steps, _ = simulate(load_network(EXAMPLE), 1.0).spikes(0)
    np.testing.assert_array_equal(pd.read_csv(tmp_path / "spikes.csv").step, steps)
    bad = tmp_path / "bad.yaml"
    bad.write_text(EXAMPLE.read_text().replace("tau: 1.63", "tau: 0", 1))
    done = subprocess.run([cpg_bin, "simulate", bad, "--duration", "1", "--out", tmp_path], capture_output=True, text=True)
    assert done.returncode == 1  # a bad file is a runtime error (2 is for usage errors)
    assert done.stderr.count("\n") == 1 and "neuron 'CPG1': tau must not be 0" in done.stderr
