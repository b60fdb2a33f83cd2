"""The CSV writer (`cpg.io.csv`) and reader (`cpg.io.tables`): exact round trips, atomic files, one-line errors."""

from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd
import pytest

from cpg.errors import UserError
from cpg.io.csv import CsvWriter, format_cell, write_csv
from cpg.io.tables import read_numeric_csv, read_records, read_rows, read_table, record_number


def test_floats_round_trip_bit_for_bit(tmp_path):
    rng = np.random.default_rng(7)
    x = np.concatenate([rng.normal(size=200) * 10.0 ** rng.integers(-300, 300, 200),
                        [0.1, 1 / 3, 2.0**-1074, 1.7976931348623157e308, -0.0, 5e-324]])
    write_csv({"k": np.arange(x.size), "x": x}, tmp_path / "t.csv")
    back = pd.read_csv(tmp_path / "t.csv")
    assert back["x"].to_numpy().tobytes() == x.tobytes()
    assert back["k"].dtype.kind == "i"


def test_one_format_for_dataframes_mappings_and_rows(tmp_path):
    df = pd.DataFrame({"a": [0.002, 1e-9], "b": [1, 2], "c": ["x", "y,z"], "d": [True, False]})
    write_csv(df, tmp_path / "frame.csv")
    write_csv({c: df[c].to_numpy() for c in df.columns}, tmp_path / "map.csv")
    write_csv(list(df.itertuples(index=False, name=None)), tmp_path / "rows.csv", columns=list(df.columns))
    texts = {p: (tmp_path / p).read_text() for p in ("frame.csv", "map.csv", "rows.csv")}
    assert len(set(texts.values())) == 1
    assert texts["frame.csv"] == 'a,b,c,d\n0.002,1,x,True\n1e-09,2,"y,z",False\n'


@pytest.mark.parametrize("value, text", [(math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"), (np.float32(0.1), "0.10000000149011612"),
                                         (np.int64(3), "3"), (None, "")])
def test_cells(value, text):
    assert format_cell(value) == text


def test_a_failure_half_way_leaves_no_file_and_keeps_the_old_one(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with CsvWriter(target, ["a"]) as w:
            w.write_columns({"a": np.arange(10)})
            raise KeyboardInterrupt
    assert target.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["t.csv"]


def test_file_appears_only_when_complete(tmp_path):
    target = tmp_path / "t.csv"
    with CsvWriter(target, ["a", "b"]) as w:
        w.write_columns({"a": [1, 2], "b": [0.5, 0.25]})
        assert not target.exists()
        w.write_rows([(3, 0.125)])
    assert target.read_text() == "a,b\n1,0.5\n2,0.25\n3,0.125\n" and w.rows == 3


def test_no_directory_is_created(tmp_path):
    with pytest.raises(UserError, match=r"cannot write CSV: directory .*nowhere does not exist"):
        write_csv({"a": [1]}, tmp_path / "nowhere" / "t.csv")
    assert not (tmp_path / "nowhere").exists()


# ---------------------------------------------------------------- reading


def write(tmp_path, text: str | bytes, name: str = "t.csv"):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


@pytest.mark.parametrize("text, fragment", [
    ("", "file is empty"),
    ("a,b,a\n1,2,3\n", "row 1: column 'a' appears twice in the header"),
    ("a,b\n1,2\n3,4,5\n", "row 3: 3 cells for 2 columns"),
    ('a,b\n1,"2\n', "not a valid CSV file"),
    ("a,b\n1,2\n", "missing column 'c' (columns are: a, b)"),
    ("c,a\n1,x\n", "row 2, column 'a': 'x' is not a number"),
    ("c,a\n1,2\n\n3,oops\n", "row 4, column 'a': 'oops' is not a number"),
])
def test_table_errors_name_file_row_and_column(tmp_path, text, fragment):
    p = write(tmp_path, text)
    with pytest.raises(UserError) as err:
        read_table(p, ["c", "a"])
    assert str(err.value).startswith(f"{p}: ") and fragment in str(err.value) and "\n" not in str(err.value)


def test_table_reads_any_number_spelling(tmp_path):
    p = write(tmp_path, "name,x\nA,1e-9\nB,-1E9\nC,1e308\nD,\n")
    df = read_table(p, ["name", "x"], text=["name"])
    assert df["x"].tolist()[:3] == [1e-9, -1e9, 1e308] and math.isnan(df["x"].iloc[3])


@pytest.mark.parametrize("data", ["a,b\n1,2\n".encode("utf-16"), b"a,b\n1,\xff\n"])
def test_table_that_is_not_utf8(tmp_path, data):
    with pytest.raises(UserError, match="not UTF-8 text"):
        read_table(write(tmp_path, data), ["a"])


def test_records_and_their_numbers(tmp_path):
    p = write(tmp_path, "parameter,value\na3,150\n\nI1_3,-1.27e5\nbad,nan\n")
    records = read_records(p, ["parameter", "value"])
    assert [line for line, _ in records] == [2, 4, 5]
    assert record_number(p, 4, records[1][1], "value") == -127000.0
    with pytest.raises(UserError, match=r"row 5, column 'value': 'nan' is not a finite number"):
        record_number(p, 5, records[2][1], "value")
    with pytest.raises(UserError, match="no data rows"):
        read_records(write(tmp_path, "a,b\n", "h.csv"))


def test_header_only_rows(tmp_path):
    header, rows = read_rows(write(tmp_path, " a , b \n"), ["a", "b"])
    assert header == ["a", "b"] and rows == []


# ---------------------------------------------------------------- gait series


def series(tmp_path, t):
    lines = ["time_s,x"] + [f"{float(v)!r},{k}" for k, v in enumerate(t)]
    return write(tmp_path, "\n".join(lines) + "\n", "s.csv")


def test_regular_series_passes_and_tiny_jitter_is_allowed(tmp_path):
    t = np.arange(50) / 60.0 + np.random.default_rng(1).uniform(-1e-5, 1e-5, 50)  # 0.06 % of a step
    out = read_numeric_csv(series(tmp_path, t), ["time_s", "x"], regular=True)
    assert out["time_s"].tobytes() == t.tobytes()


def test_a_gap_is_reported_with_its_rows(tmp_path):
    t = np.arange(50) / 60.0
    t[30:] += 1000.0  # the 1000 s gap inside a stride
    with pytest.raises(UserError) as err:
        read_numeric_csv(series(tmp_path, t), ["time_s", "x"], regular=True)
    message = str(err.value)
    assert "rows 31-32, column 'time_s': a step of 1000.02 s" in message
    assert "the series' step is 0.0166667 s (1 irregular step(s)" in message
    # without `regular` (e.g. the events file) the same times are accepted
    read_numeric_csv(series(tmp_path, t), ["time_s", "x"])


def test_time_must_increase(tmp_path):
    with pytest.raises(UserError, match=r"row 4, column 'time_s': 0.1 s does not come after the previous row's 0.2 s"):
        read_numeric_csv(series(tmp_path, [0.0, 0.2, 0.1]), ["time_s", "x"])
