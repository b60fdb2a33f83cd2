"""Network files round-trip exactly, meta (joint mappings) included; `cpg angles` records every run."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cpg.cli import main
from cpg.model.network import Connection, Network, Neuron, load_network, save_network
from cpg.record import read_mcap

HCO = dict(vthresh=0.4, a=150.0, b=50.0, ginc=0.2736, d=-35.0, tau=1.6251, c=0.0, t_reset=0.2)


def hip_network() -> Network:
    """table07's half-centre driving one hip (flexor CPG1 minus extensor CPG2), with its joint mapping."""
    meta = {
        "joints": [{
            "name": "left_hip",
            "terms": {"CPG1": 1.0, "CPG2": np.float64(-1.0)},
            "range_deg": (-10.0, 35.0),
            "filter": {"fc1": 15.0, "fc2": 2.0, "A": 140.0, "B": 15.0},
        }],
    }
    return Network(
        neurons=(Neuron("CPG1", **HCO), Neuron("CPG2", **HCO)),
        connections=(Connection("CPG1", "CPG2", -127181.0), Connection("CPG2", "CPG1", -127181.0)),
        name="hip", meta=meta,
    )


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_network_file_round_trip_keeps_values_and_meta(tmp_path, suffix):
    net = hip_network().with_neurons(CPG1={"a": 150.00000000000003})  # a float that needs all 17 digits
    path = tmp_path / f"net{suffix}"
    save_network(net, path)
    back = load_network(path)
    assert back == net
    assert back.neurons[0].a == 150.00000000000003
    assert back.meta["joints"][0]["terms"] == {"CPG1": 1.0, "CPG2": -1.0}
    assert back.meta["joints"][0]["range_deg"] == [-10.0, 35.0]


def test_cpg_angles_writes_csv_and_recordings_for_a_single_joint(tmp_path, capsys):
    path = tmp_path / "hip.yaml"
    save_network(hip_network(), path)
    out = tmp_path / "out"
    assert main(["angles", str(path), "--duration", "2", "--out", str(out), "--scale-from", "0.7"]) == 0
    table = pd.read_csv(out / "angles.csv")
    assert list(table.columns) == ["tick", "time_s", "left_hip_deg"]
    assert np.allclose(np.diff(table["time_s"]), 0.02)  # one command per 20 ms servo tick
    assert table["tick"].tolist() == list(range(100))
    late = table[table["time_s"] >= 0.7]["left_hip_deg"]
    assert late.min() >= -10.0 - 1e-6 and late.max() <= 35.0 + 1e-6
    rec = read_mcap(out / "angles.mcap")
    assert rec.metadata["stage"] == "angles"
    assert rec.spikes is not None and len(rec.spikes.times) > 0
    assert set(rec.spikes.neurons) == {0, 1}
    assert "left_hip" in rec.joints.values
    assert (out / "angles.rrd").stat().st_size > 0
    assert "angles.mcap" in capsys.readouterr().out
