"""The half-centre stage's runs (cpg.protocols.half_centre_runs): the thesis' reported numbers read
from table04, the single-neuron demos against the firing condition, table07's spikes per burst
against a count written differently."""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.protocols.half_centre_runs import single_neuron_demos, table07_runs, thesis_ifa

THESIS = Path(__file__).resolve().parents[1] / "data" / "thesis"
HEADER = "model,reported_start_below_hz,reported_steady_hz,reported_steady_from_s,reported_behaviour\n"


def quiet(_line):
    pass


def test_thesis_ifa_reads_the_ifa_row_whatever_the_row_order(tmp_path):
    table = tmp_path / "t4.csv"
    table.write_text(HEADER + "IFA2,0.4,,,words\nIFA,0.25,0.75,3.5,more words\n")
    assert thesis_ifa(table) == {"steady_hz": 0.75, "start_below_hz": 0.25, "steady_from_s": 3.5}


def test_the_committed_table04_holds_the_numbers_its_words_state():
    import csv

    with open(THESIS / "table04_ifa2_test.csv", newline="") as fh:
        ifa = next(row for row in csv.DictReader(fh) if row["model"] == "IFA")
    numbers = thesis_ifa(THESIS / "table04_ifa2_test.csv")
    words = ifa["reported_behaviour"]
    assert f"below {numbers['start_below_hz']:g} Hz" in words
    assert f"steady {numbers['steady_hz']:g} Hz" in words
    assert f"about {numbers['steady_from_s']:g} s" in words


@pytest.mark.parametrize("rows, message", [
    ("IFA2,0.4,,,words\n", "no IFA row"),
    ("IFA,0.5,,7.6,words\n", "reported_steady_hz"),
])
def test_thesis_ifa_refuses_a_table_without_the_numbers(tmp_path, rows, message):
    table = tmp_path / "t4.csv"
    table.write_text(HEADER + rows)
    with pytest.raises(UserError, match=message):
        thesis_ifa(table)


def test_single_neuron_demos_fire_only_where_the_steady_state_crosses_threshold():
    """Plain IFA's v rises towards a / b at most (adaptation only pulls it down): an input with
    a / b < vthresh never fires (table11's printed a_on = 10), a_on = 24 > b vthresh does."""
    sn = {"table": THESIS / "table11_single_neuron_demo.csv", "a_on": 24, "t_on_s": 0.5, "t_off_s": 2.5,
          "duration_s": 3.0}
    summary, runs = single_neuron_demos(sn, "split", quiet)
    assert set(summary) == set(runs) and summary
    for name, s in summary.items():
        assert (s["printed_a_on"] / s["b"] >= s["vthresh"]) == (s["spikes_with_printed_a_on"] > 0), name
        assert s["spikes"] > 0 and sn["a_on"] / s["b"] > s["vthresh"]
        spikes = runs[name].spike_times()
        assert len(spikes) == s["spikes"]
        assert spikes.min() >= sn["t_on_s"] and spikes.max() < sn["t_off_s"]  # no input, no spikes


def test_table07_spikes_per_burst_counts_cpg1_spikes_between_onsets():
    t7 = {"table": THESIS / "table07_hco_1p5hz.csv", "duration_s": 3.0, "steady_tolerance": 0.01}
    summary, shown = table07_runs(t7, ["split"], quiet)
    s, run = summary["split"], shown["split"]
    times = np.flatnonzero(run.res.raster[0, :, 0]) * run.net.h
    onsets = s["onsets_s"]
    expected = [sum(1 for t in times if a <= t < b) for a, b in zip(onsets, onsets[1:])]
    assert s["cpg1_spikes_per_burst"] == expected and len(expected) >= 2
    assert s["frequency_hz"] == pytest.approx([1 / (b - a) for a, b in zip(onsets, onsets[1:])])
