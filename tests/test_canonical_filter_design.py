"""The filter design demonstration (cpg.protocols.canonical_filter_design) on table07's 1.5 Hz
half-centre: its period is the oscillator's, the hip angle spans the hip range over the measured
whole periods, and the difference signal is CPG1's spikes minus CPG2's."""

from pathlib import Path

import numpy as np
import pytest

from cpg.model.topologies import HIP_RANGE_DEG
from cpg.protocols.canonical_filter_design import filter_design
from cpg.protocols.half_centre import table07_network

TABLE07 = Path(__file__).resolve().parents[1] / "data" / "thesis" / "table07_hco_1p5hz.csv"
DEMO = {"fc1": 15.0, "fc2": 1.0, "adaptive": {"A": 140.0, "B": 15.0}, "duration_s": 4.0, "settle_s": 1.0,
        "psd_fraction": 0.95, "psd_band_max_hz": 50.0}


@pytest.fixture(scope="module")
def design():
    return filter_design(table07_network(TABLE07, "split"), DEMO, 0.02, lambda _line: None)


def test_the_period_is_the_half_centres_and_the_spectrum_peaks_near_it(design):
    period = design.summary["period_s"]
    assert period == pytest.approx(1 / 1.5, rel=0.1)  # table07 is the thesis' 1.5 Hz half-centre
    low = (design.freqs > 0) & (design.freqs < 10)
    peak = design.freqs[low][np.argmax(design.psd[low])]
    assert peak == pytest.approx(1 / period, rel=0.15)


def test_the_signal_is_a_difference_of_spike_trains(design):
    assert set(np.unique(design.signal)) <= {-1.0, 0.0, 1.0}
    assert (design.signal == 1).any() and (design.signal == -1).any()
    assert design.t[1] - design.t[0] == pytest.approx(design.summary["step_s"])


def test_each_variant_spans_the_hip_range_over_the_window(design):
    assert len(design.angles) == 2
    start, end = design.window
    assert end - start == pytest.approx(2 * design.summary["period_s"])
    k0 = int(round(start / design.summary["step_s"]))
    for angle in design.angles.values():
        settled = angle[k0:]
        assert settled.min() >= HIP_RANGE_DEG[0] - 1.0 and settled.max() <= HIP_RANGE_DEG[1] + 1.0
        assert settled.max() - settled.min() > 0.9 * (HIP_RANGE_DEG[1] - HIP_RANGE_DEG[0])
    assert design.summary["servo_tick_s"] == pytest.approx(0.02)
