"""The spike-count search's outputs (cpg.protocols.half_centre_nsga2) on constructed repeats: CSV rows
that round-trip the genes, the best solution overall, exact hits and the windows in steps."""

import csv
import io
from pathlib import Path

import numpy as np

from cpg.protocols import half_centre_nsga2 as search
from cpg.protocols.half_centre import SearchRepeat, count_objectives

ROOT = Path(__file__).resolve().parents[1]
NSGA2 = {"bounds": ROOT / "data" / "thesis" / "table05_nsga2_bounds.csv", "fixed": {"vthresh": 0.4, "c": 0.0, "b": 50.0,
         "t_reset": 0.2}, "targets": [15, 5], "window_ends_s": [0.168, 0.334], "tau_floor": 0.001}


def repeat(seed, n1, n2, genes=None):
    n1, n2 = np.array(n1), np.array(n2)
    genes = np.arange(4 * len(n1), dtype=float).reshape(-1, 4) / 7 if genes is None else genes
    return SearchRepeat(seed=seed, genes=genes, n1=n1, n2=n2, objectives=count_objectives(n1, n2, (15, 5)),
                        best_per_generation=np.array([9.0, 4.0]))


def test_population_rows_round_trip_the_genes_and_flag_each_repeats_best():
    reps = [repeat(3, [14, 15, 10], [5, 5, 5]), repeat(8, [13, 12], [4, 9])]
    text = io.StringIO()
    csv.writer(text).writerows(search.population_rows(reps))
    rows = list(csv.reader(io.StringIO(text.getvalue())))
    assert len(rows) == 5 and all(len(r) == len(search.POPULATION_HEADER) for r in rows)
    np.testing.assert_array_equal(np.array([[float(x) for x in r[3:7]] for r in rows[:3]]), reps[0].genes)
    assert [r[-1] for r in rows] == ["0", "1", "0", "1", "0"]
    assert list(search.generation_rows(reps[:1])) == [[1, 3, 1, 9.0], [1, 3, 2, 4.0]]


def test_summary_picks_the_overall_best_and_counts_exact_hits():
    spec = search.spike_count_spec(NSGA2, "split")
    reps = [repeat(3, [14, 12], [5, 5]), repeat(8, [15, 15, 11], [5, 5, 5])]
    s = search.summary(reps, spec, ROOT / "data" / "thesis" / "table07_hco_1p5hz.csv")
    assert s["best"]["repeat"] == 2 and s["best"]["solution"] == 1 and s["best"]["f1_plus_f2"] == 0.0
    assert s["exact_hits_per_repeat"] == [0, 2]
    assert [r["solution"] for r in s["best_per_repeat"]] == [1, 1]
    assert s["windows_steps"] == [[0, spec.split_step - 1], [spec.split_step, spec.n_steps - 1]]
    assert spec.n_steps == 168 and spec.split_step == 85  # 0.334 s and 0.168 s of 2 ms steps
