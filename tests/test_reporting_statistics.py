"""Report tables that scale with the seed count: quantiles per target, counts, seed captions."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from cpg.reporting import count_summary, quantile_table, seed_summary


def linear_quantile(values, q):
    """Order-statistic interpolation written out: position q (n - 1) between sorted values."""
    xs = sorted(values)
    pos = q * (len(xs) - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def test_quantile_table_has_one_row_per_target_whatever_the_seed_count():
    rng = np.random.default_rng(3)
    runs = pd.DataFrame({"frequency_hz": np.repeat([0.5, 1.0, 2.0], 100), "seed": np.tile(range(100), 3),
                         "generations": rng.integers(1, 11, 300)})
    table = quantile_table(runs, ["frequency_hz"], ["generations"])
    assert list(table["frequency_hz"]) == [0.5, 1.0, 2.0]  # first-seen order, 3 rows for 300 runs
    for row in table.itertuples():
        values = runs.loc[runs.frequency_hz == row.frequency_hz, "generations"].tolist()
        assert row.runs == 100
        assert row.mean == pytest.approx(sum(values) / len(values))
        for q, got in ((0.05, row.q05), (0.25, row.q25), (0.5, row.q50), (0.75, row.q75), (0.95, row.q95)):
            assert got == pytest.approx(linear_quantile(values, q))


def test_quantile_table_groups_by_several_keys_and_columns():
    runs = pd.DataFrame({"sweep": ["a", "a", "b", "b", "b"], "phase": [90, 90, 45, 45, 45],
                         "generations": [1, 3, 2, 4, 9], "fitness": [0.5, 0.1, 2.0, 1.0, 3.0]})
    table = quantile_table(runs, ["sweep", "phase"], ["generations", "fitness"], quantiles=(0.5,))
    assert table[["sweep", "phase", "quantity"]].values.tolist() == [
        ["a", 90, "generations"], ["a", 90, "fitness"], ["b", 45, "generations"], ["b", 45, "fitness"]]
    assert table["q50"].tolist() == [2.0, 0.3, 4.0, 2.0]
    assert table["runs"].tolist() == [2, 2, 3, 3]


def test_quantile_table_refuses_no_runs():
    with pytest.raises(ValueError):
        quantile_table(pd.DataFrame({"k": [], "v": []}), ["k"], ["v"])


def test_count_summary_and_seed_summary():
    assert count_summary([4, 3, 4, 4, 3, 5]) == "3 ×2, 4 ×3, 5 ×1"
    assert seed_summary([3, 1, 2]) == "1, 2, 3"
    assert seed_summary(range(1, 101)) == "100 seeds, 1 .. 100"
