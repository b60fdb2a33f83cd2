"""cpg.protocols.canonical: the canonical_application rule's table lookups and per-frequency design."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.errors import UserError
from cpg.protocols.canonical import (
    APPLICATION_JOINTS, analyse, application_at, canonical_application, filter_at, row_at, rows_with_phase,
)
from cpg.protocols.filter_tuning import FilterGrid
from cpg.readout.filter import FilterParams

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
    # the table15 run is exactly the stage's analyse of the application network
    _, direct = analyse(canonical_application(row1, row2, f, hip, knee), f, 2, 4)
    assert summary["by_filters"]["table15"]["frequency_hz"] == direct["frequency_hz"]
    assert summary["by_filters"]["table15"]["phases"] == direct["phases"]
    # tuned filters reuse the spikes: same raster, same measured frequency
    np.testing.assert_array_equal(runs["tuned"][1].result.raster, runs["table15"][1].result.raster)
    assert summary["by_filters"]["tuned"]["frequency_hz"] == direct["frequency_hz"]
    assert set(summary["by_filters"]["tuned"]["filters"]) == set(APPLICATION_JOINTS)
    assert summary["by_filters"]["table15"]["filters"]["left_hip"]["fc2"] == hip.fc2
    assert 0 <= summary["diagnostics"]["knee_onset_lag_deg"] < 360
