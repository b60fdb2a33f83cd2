"""The same data has the same CSV columns whichever command wrote it.

`cpg simulate` on a controller's network and `cpg angles --cold` on the controller (from rest,
as `simulate` starts) run the same network from the same state: their ``spikes.csv`` must have
the same columns and, by construction, the same rows.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import yaml

from cpg.cli import main

CONTROLLER = Path(__file__).resolve().parent / "data" / "firmware" / "half_centre_controller.yaml"


def test_simulate_and_angles_write_the_same_spikes_csv(tmp_path, capsys):
    data = yaml.safe_load(CONTROLLER.read_text())
    network = tmp_path / "network.yaml"
    network.write_text(yaml.safe_dump({**data["network"], "name": "half_centre"}))
    assert main(["simulate", str(network), "--duration", "2", "--out", str(tmp_path / "s"), "--no-record"]) == 0
    assert main(["angles", str(CONTROLLER), "--cold", "--duration", "2", "--out", str(tmp_path / "a"),
                 "--no-record"]) == 0
    capsys.readouterr()
    simulated = pd.read_csv(tmp_path / "s" / "spikes.csv")
    ticked = pd.read_csv(tmp_path / "a" / "spikes.csv")
    assert list(simulated.columns) == list(ticked.columns) == ["step", "time_s", "neuron"]
    assert set(simulated.neuron) == {"CPG1", "CPG2"}  # names as in the file, not indices
    assert len(simulated) > 4
    pd.testing.assert_frame_equal(simulated, ticked)
    assert (simulated.time_s == simulated.step * data["network"]["h"]).all()
