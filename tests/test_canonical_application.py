"""cpg.protocols.canonical: the canonical_application rule's table lookups and per-frequency design."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.errors import UserError
from cpg.protocols.canonical import (
    APPLICATION_JOINTS, application_at, filter_at, row_at, rows_with_phase,
)
from cpg.protocols.filter_tuning import FilterGrid
from cpg.model.readout import FilterParams

DATA = Path(__file__).resolve().parents[1] / "data" / "thesis"
S1, S2, T15 = (DATA / n for n in ("table12_stage1_frequency.csv", "table13_stage2_phase.csv",
                                  "table15_canonical_filters.csv"))


def test_table_lookups():
    stage2 = rows_with_phase(pd.read_csv(S2), 90.0, S2)
    assert set(stage2["phase_deg"]) == {90}
    with pytest.raises(UserError, match="phase_deg 33"):
        rows_with_phase(pd.read_csv(S2), 33.0, S2)
    no_phase = pd.read_csv(S1)
    assert rows_with_phase(no_phase, 90.0, S1) is no_phase  # a table of one phase is used as it is
    row = row_at(pd.read_csv(S1), 0.75, "stage 1")
    assert row["a"] == 262.34 and row["I12"] == -1877
    with pytest.raises(UserError, match="no row for 9.5 Hz"):
        row_at(pd.read_csv(S1), 9.5, "stage 1")
    assert filter_at(pd.read_csv(T15), 0.5, "knee", T15) == FilterParams(15.0, 0.25, 160.0, 8.0)
    with pytest.raises(UserError, match="no ankle filter"):
        filter_at(pd.read_csv(T15), 0.5, "ankle", T15)


def test_application_at_measures_table15_and_tuned_filters_on_the_same_spikes():
    f = 1.5
    row1, row2 = row_at(pd.read_csv(S1), f, "stage 1"), row_at(rows_with_phase(pd.read_csv(S2), 90.0, S2), f, "stage 2")
    filters = pd.read_csv(T15)
    hip, knee = filter_at(filters, f, "hip", T15), filter_at(filters, f, "knee", T15)
    cfg = {"settle_periods": 2, "check_periods": 4}
    grid = FilterGrid.from_config({"fc2_hz": {"min": 1.0, "max": 6.0, "step": 1.0}, "A": [0, 160], "B": [0, 8]})
    runs, summary = application_at(row1, row2, f, hip, knee, cfg, grid, 0.02)
    top, run, _ = runs["table15"]
    # independent expectation, measured here on the raster with a plain gap rule (not cpg.analysis.bursts):
    # the network is the stage-1 oscillator of 1.5 Hz and the stage-2 neuron placed 90 deg after CPG1
    onsets = {n: _onsets(run.result.raster[0, :, i], top.network.h) for n, i in (("CPG1", 0), ("LKE", top.network.index("LKE")))}
    settle = cfg["settle_periods"] / f
    cpg1 = onsets["CPG1"][onsets["CPG1"] >= settle]
    period = float(np.median(np.diff(cpg1)))
    lke = np.array([onsets["LKE"][onsets["LKE"] > t][0] - t for t in cpg1[:-1]]) / period * 360
    by15 = summary["by_filters"]["table15"]
    assert by15["frequency_hz"] == pytest.approx(1 / period, abs=1e-9)
    # the thesis' table12 row meets the stage-1 criterion at 1.5 Hz (<1 % off, tests/test_reproduction.py)
    assert by15["frequency_hz"] == pytest.approx(f, rel=0.01)
    # PHASES placed the knee neuron 90 deg after CPG1; one 2 ms step is 1.1 deg at 1.5 Hz: allow 2 steps
    assert summary["diagnostics"]["knee_onset_lag_deg"] == pytest.approx(float(np.median(lke)), abs=1e-6)
    assert summary["diagnostics"]["knee_onset_lag_deg"] == pytest.approx(90.0, abs=2 * 360 * top.network.h * f)
    assert by15["phases"]["LKE"]["measured_deg"] == summary["diagnostics"]["knee_onset_lag_deg"]
    # tuned filters reuse the spikes: same raster, same measured frequency
    np.testing.assert_array_equal(runs["tuned"][1].result.raster, runs["table15"][1].result.raster)
    assert summary["by_filters"]["tuned"]["frequency_hz"] == by15["frequency_hz"]
    assert set(summary["by_filters"]["tuned"]["filters"]) == set(APPLICATION_JOINTS)
    assert by15["filters"]["left_hip"]["fc2"] == hip.fc2
    # the table15 filters are the ones in force in the table15 run, not the tuned ones
    assert top.joints.joint("left_knee").filter == knee and top.joints.joint("left_hip").filter == hip


def _onsets(spikes, h, gap_s=0.1):
    """Burst onsets (s) of one neuron's 0/1 spike train: a spike after a silence of more than `gap_s`, or the first."""
    t = np.flatnonzero(spikes) * h
    return t[np.r_[True, np.diff(t) > gap_s]]
