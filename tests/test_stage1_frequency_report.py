"""Stage 1's report rows (cpg.sections.stage1_frequency) on constructed tables, and the
one table12 oscillator the thesis' table14 reprints with another ginc."""

from pathlib import Path

import pandas as pd

from cpg.io.tables import read_table
from cpg.sections import stage1_frequency as s1
from cpg.search.objectives import STAGE1_GENES

THESIS = Path(__file__).resolve().parents[1] / "data" / "thesis"


def test_threshold_text_drops_the_exponents_leading_zero():
    assert s1.threshold_text(9e-06) == "9e-6"
    assert s1.threshold_text(2.5e+20) == "2.5e+20"
    assert s1.threshold_text(0.001) == "0.001"


def test_table14_reprints_the_0p5hz_oscillator_with_ginc_0p0224():
    """The thesis' table14 repeats table12's oscillators; only its 0.5 Hz row has another ginc."""
    table12 = read_table(THESIS / "table12_stage1_frequency.csv", ["frequency_hz", *STAGE1_GENES])
    table14 = read_table(THESIS / "table14_stage2_phase_I23x1000.csv", [*s1.SHARED, "ginc"])
    reprint, caption = s1.reprinted_rows(table12, table14)
    assert reprint["frequency_hz"].tolist() == [0.5]
    assert reprint["ginc"].tolist() == [0.0224] and list(reprint.columns) == list(table12.columns)
    assert caption == "Table12's 0.5 Hz row with table14's ginc = 0.0224 (table12: 0.02)"


def test_reprinted_rows_ignore_identical_reprints_and_repeats():
    osc = dict(frequency_hz=1.0, vthresh=0.4, a=1.0, b=2.0, d=-3.0, tau=0.5)
    table12 = pd.DataFrame([{**osc, "ginc": 0.1}, {**osc, "frequency_hz": 2.0, "ginc": 0.2}])
    table14 = pd.DataFrame([{**osc, "ginc": 0.1}, {**osc, "frequency_hz": 2.0, "ginc": 0.3},
                            {**osc, "frequency_hz": 2.0, "ginc": 0.3}])  # two phases of one oscillator
    reprint, _ = s1.reprinted_rows(table12, table14)
    assert reprint.to_dict("records") == [{**osc, "frequency_hz": 2.0, "ginc": 0.3}]


def test_comparison_rows_count_met_frequencies_and_compare_generations_with_figure_58():
    table = pd.DataFrame({"frequency_hz": [0.5, 1.0, 1.5], "measured_frequency_hz": [0.5, 1.02, 1.49],
                          "fitness_s2": [1e-6, 2e-5, 5e-6], "generations": [1, 4, 2]})
    replay = {"split": pd.DataFrame({"reproduces": ["yes", "no", "yes"]}),
              "joint": pd.DataFrame({"reproduces": ["no", "no", "yes"]})}
    rows = s1.comparison_rows(table, table, replay, 9e-6, seed=7)
    assert rows[0]["quantity"] == "frequencies meeting fitness < 9e-6 s^2"
    assert rows[0]["ours"] == "2/3" and rows[0]["match"] == "no"
    assert rows[1]["ours"] == 4 and rows[1]["match"] == "no" and rows[1]["note"].startswith("seed 7")
    assert rows[2]["ours"] == 2.33
    assert abs(rows[3]["ours"] - 0.02) < 1e-12
    assert rows[4]["ours"] == "2 / 1"
