"""CSV tables the project reads: thesis tables, stage tables, gait series and events.

One reader for all of them, with one-line errors naming the file, the row (its line number
in the file; the header is row 1) and the column: text that is not UTF-8, a malformed CSV,
a header naming a column twice, a missing column, a cell that is not a finite number (any
spelling Python's float() reads: ``1e-9``, ``-1E9``, ``1.5``), an empty file. Gait series
must also have strictly increasing, regular time steps (`REGULAR_STEP_TOLERANCE`): a gap
inside a stride would distort the averaged cycle without any visible error.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

if TYPE_CHECKING:  # pandas is imported by read_table only (0.6 s a job start-up saves)
    import pandas as pd

from cpg.errors import UserError
from cpg.io.text import read_text

#: A gait time step may differ from the series' median step by at most this fraction.
REGULAR_STEP_TOLERANCE = 0.01

Rows = list[tuple[int, list[str]]]


def read_rows(path: str | Path, required: Sequence[str] = (), what: str = "table") -> tuple[list[str], Rows]:
    """Header and (line number, cells) rows of a CSV file; blank rows are skipped."""
    path = Path(path)
    text = read_text(path, what)
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    try:
        lines = [(reader.line_num, cells) for cells in reader]
    except csv.Error as exc:
        raise UserError(f"{path}: line {reader.line_num}: not a valid CSV file ({exc})") from None
    if not lines:
        raise UserError(f"{path}: file is empty")
    header = [h.strip() for h in lines[0][1]]
    seen: set[str] = set()
    for name in header:
        if name in seen:
            raise UserError(f"{path}: row 1: column {name!r} appears twice in the header")
        seen.add(name)
    rows = [(n, cells) for n, cells in lines[1:] if any(c.strip() for c in cells)]
    for n, cells in rows:
        if len(cells) > len(header):
            raise UserError(f"{path}: row {n}: {len(cells)} cells for {len(header)} columns")
    missing = [c for c in required if c not in header]
    if missing:
        raise UserError(f"{path}: missing column {missing[0]!r} (columns are: {', '.join(header)})")
    return header, rows


def cell(path: str | Path, line: int, header: Sequence[str], cells: Sequence[str], column: str) -> str:
    k = list(header).index(column)
    if k >= len(cells):
        raise UserError(f"{path}: row {line}, column {column!r}: value is missing")
    return cells[k].strip()


def number(path: str | Path, line: int, column: str, text: str) -> float:
    """A cell as a finite float, or a one-line error naming file, row and column."""
    try:
        x = float(text)
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x):
        raise UserError(f"{path}: row {line}, column {column!r}: {text!r} is not a finite number")
    return x


def read_records(path: str | Path, required: Sequence[str] = (), what: str = "table") -> list[tuple[int, dict[str, str]]]:
    """(line number, column -> cell text) for every data row; at least one row."""
    header, rows = read_rows(path, required, what)
    if not rows:
        raise UserError(f"{path}: no data rows")
    return [(n, {h: (cells[k].strip() if k < len(cells) else "") for k, h in enumerate(header)}) for n, cells in rows]


def record_number(path: str | Path, line: int, record: Mapping[str, str], column: str) -> float:
    """One numeric cell of a record from `read_records`."""
    if column not in record:
        raise UserError(f"{path}: missing column {column!r}")
    return number(path, line, column, record[column])


def read_table(path: str | Path, required: Sequence[str], text: Sequence[str] = ()) -> "pd.DataFrame":
    """A CSV table with its `required` columns present and, unless named in `text`, numeric.

    Empty numeric cells are allowed (NaN; callers that need every value check finiteness).
    """
    import pandas as pd  # here, not at the top: jobs that read only plain tables skip its ~0.6 s import

    path = Path(path)
    header, rows = read_rows(path, required)
    try:
        df = pd.read_csv(io.StringIO(read_text(path, "table")))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        raise UserError(f"{path}: cannot read table ({' '.join(str(exc).split())})") from None
    lines = [n for n, _ in rows]
    for c in (c for c in required if c not in text):
        values = pd.to_numeric(df[c], errors="coerce")
        bad = np.flatnonzero(values.isna() & df[c].notna())
        if len(bad):
            line = lines[bad[0]] if bad[0] < len(lines) else bad[0] + 2
            raise UserError(f"{path}: row {line}, column {c!r}: {df[c].iloc[bad[0]]!r} is not a number")
        df[c] = values
    return df


def read_numeric_csv(path: str | Path, columns: Sequence[str], time_column: str | None = "time_s",
                     regular: bool = False) -> dict[str, np.ndarray]:
    """The named columns as float arrays, validated cell by cell.

    If `time_column` is given it must strictly increase; with `regular` its steps must also
    be equal within `REGULAR_STEP_TOLERANCE` of the median step (the first gap is reported
    with its rows).
    """
    path = Path(path)
    header, rows = read_rows(path, columns)
    out = {c: np.empty(len(rows)) for c in columns}
    for r, (line, cells) in enumerate(rows):
        for c in columns:
            out[c][r] = number(path, line, c, cell(path, line, header, cells, c))
    if time_column is not None:
        t = out[time_column]
        bad = np.flatnonzero(np.diff(t) <= 0)
        if len(bad):
            r = bad[0] + 1
            raise UserError(
                f"{path}: row {rows[r][0]}, column {time_column!r}: {t[r]:g} s does not come after "
                f"the previous row's {t[r - 1]:g} s (time must strictly increase)")
        if regular and len(t) >= 3:
            steps = np.diff(t)
            typical = float(np.median(steps))
            off = np.flatnonzero(np.abs(steps - typical) > REGULAR_STEP_TOLERANCE * typical)
            if len(off):
                r = off[0] + 1
                raise UserError(
                    f"{path}: rows {rows[r - 1][0]}-{rows[r][0]}, column {time_column!r}: a step of "
                    f"{steps[off[0]]:.6g} s from {t[r - 1]:g} s to {t[r]:g} s, but the series' step is "
                    f"{typical:.6g} s ({len(off)} irregular step(s); time steps must be regular within "
                    f"{REGULAR_STEP_TOLERANCE:.0%})")
    return out


def read_events(path: str | Path, columns: Sequence[str] = ("time_s", "leg", "event"),
                legs: Sequence[str] = ("left", "right")) -> list[tuple[int, float, str, str]]:
    """(line, time_s, leg, event) rows of a gait events CSV, in time order, legs checked."""
    path = Path(path)
    header, rows = read_rows(path, columns)
    out = []
    previous = -math.inf
    t_col, leg_col, event_col = columns
    for line, cells in rows:
        t = number(path, line, t_col, cell(path, line, header, cells, t_col))
        if t < previous:
            raise UserError(f"{path}: row {line}, column {t_col!r}: {t:g} s comes before the previous event's {previous:g} s")
        previous = t
        who = cell(path, line, header, cells, leg_col)
        if who not in legs:
            raise UserError(f"{path}: row {line}, column {leg_col!r}: {who!r} is not one of {', '.join(legs)}")
        out.append((line, t, who, cell(path, line, header, cells, event_col)))
    return out
