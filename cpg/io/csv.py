"""The one CSV writer: atomic (temporary name, renamed when complete) and one float format.

Every float is written with Python's ``repr`` (the shortest text that reads back to the
same bits), so a CSV round-trips exactly and every CSV the project writes looks the same.
A run interrupted or failing half-way (an exception, Ctrl-C) leaves no file at ``path``:
the temporary file is removed and an older file of that name is left untouched.
"""

from __future__ import annotations

import contextlib
import csv as _csv
import math
import os
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

import numpy as np

from cpg.errors import UserError


def format_cell(value: Any) -> str:
    """One cell: floats as ``repr`` (nan, inf, -inf spelled so), ints as digits, bools as True/False."""
    if isinstance(value, (bool, np.bool_)):
        return "True" if value else "False"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return repr(x) if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))
    if value is None:
        return ""
    return str(value)


@contextlib.contextmanager
def atomic_path(path: str | Path, what: str = "file") -> Iterator[Path]:
    """Yield a temporary path next to `path`; rename it to `path` if the block completes.

    The parent directory must exist (no directory is created silently). On any exception,
    KeyboardInterrupt included, the temporary file is removed and the exception propagates.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise UserError(f"{path}: cannot write {what}: directory {path.parent} does not exist")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        _remove(tmp)
        raise UserError(f"{path}: cannot write {what} ({exc.strerror or exc})") from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(tmp: Path) -> None:
    with contextlib.suppress(OSError):
        tmp.unlink()


class CsvWriter:
    """Append rows chunk by chunk to a CSV that appears at `path` only when closed without error.

    ``with CsvWriter(path, ["step", "v"]) as w: w.write_columns({"step": k, "v": v})``.
    """

    def __init__(self, path: str | Path, columns: Sequence[str], what: str = "CSV"):
        self.path = Path(path)
        self.columns = [str(c) for c in columns]
        self.what = what
        self.rows = 0
        self._ctx = atomic_path(self.path, what)
        self._fh = None

    def __enter__(self) -> "CsvWriter":
        tmp = self._ctx.__enter__()
        try:
            self._fh = open(tmp, "w", newline="")
        except OSError as exc:
            self._ctx.__exit__(type(exc), exc, exc.__traceback__)
            raise UserError(f"{self.path}: cannot write {self.what} ({exc.strerror or exc})") from None
        self._writer = _csv.writer(self._fh, lineterminator="\n")
        self._writer.writerow(self.columns)
        return self

    def write_rows(self, rows: Iterable[Sequence[Any]]) -> None:
        for row in rows:
            if len(row) != len(self.columns):
                raise ValueError(f"{self.path}: row of {len(row)} cells for {len(self.columns)} columns")
            self._writer.writerow([format_cell(v) for v in row])
            self.rows += 1

    def write_columns(self, columns: Mapping[str, Any]) -> None:
        """Rows given column-wise (arrays of equal length), in this writer's column order."""
        arrays = [np.asarray(columns[c]) for c in self.columns]
        n = len(arrays[0]) if arrays else 0
        if any(len(a) != n for a in arrays):
            raise ValueError(f"{self.path}: columns of unequal length")
        # repr of each float, column-wise: one Python call per cell but no per-row overhead
        text = [_column_text(a) for a in arrays]
        self._fh.writelines(",".join(cells) + "\n" for cells in zip(*text))
        self.rows += n

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if self._fh is not None:
                self._fh.close()
        finally:
            return bool(self._ctx.__exit__(exc_type, exc, tb))


def _column_text(a: np.ndarray) -> list[str]:
    if a.dtype.kind == "f":  # repr spells nan, inf and -inf as format_cell does
        return list(map(repr, a.astype(np.float64).tolist()))
    if a.dtype.kind in "iu":
        return list(map(str, a.tolist()))
    return [_quote(format_cell(x)) for x in a.tolist()]


def _quote(text: str) -> str:
    if any(ch in text for ch in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def command_column_names(joint_names: Sequence[str]) -> list[str]:
    """The one shape of a table of joint commands: ``tick``, ``time_s``, ``<joint>_deg`` (see `command_columns`)."""
    return ["tick", "time_s", *(f"{name}_deg" for name in joint_names)]


def command_columns(ticks: Any, tick_s: float, joint_names: Sequence[str], angles_deg: Any) -> dict[str, np.ndarray]:
    """Joint commands as CSV columns, the same whoever writes them (`cpg angles`' angles.csv, `cpg hw run`'s
    plan.csv; the columns of `RunResult.table`, the pipeline's gait CSVs): ``tick`` (0-based servo tick), ``time_s`` =
    (tick + 1) * tick_s (the end of the tick whose updates computed the command) and ``<joint>_deg``
    (angles_deg (ticks, joints), NaN where there is no command)."""
    ticks = np.asarray(ticks, dtype=np.int64)
    angles = np.asarray(angles_deg, dtype=np.float64)
    if angles.shape != (len(ticks), len(joint_names)):
        raise ValueError(f"command_columns: angles of shape {angles.shape} for {len(ticks)} ticks and {len(joint_names)} joints")
    return {"tick": ticks, "time_s": (ticks + 1) * tick_s, **{f"{name}_deg": angles[:, k] for k, name in enumerate(joint_names)}}


def write_csv(table: Any, path: str | Path, columns: Sequence[str] | None = None, what: str = "CSV") -> Path:
    """Write a table to `path` atomically, floats as ``repr``; returns the path.

    `table` is a pandas DataFrame (its columns, no index), a mapping column -> array, or an
    iterable of rows (then `columns` names them).
    """
    path = Path(path)
    if hasattr(table, "to_dict") and hasattr(table, "columns"):  # a DataFrame
        cols = [str(c) for c in table.columns] if columns is None else list(columns)
        data = {str(c): table[c].to_numpy() for c in table.columns}
        with CsvWriter(path, cols, what) as w:
            w.write_columns(data)
        return path
    if isinstance(table, Mapping):
        cols = [str(c) for c in table] if columns is None else list(columns)
        with CsvWriter(path, cols, what) as w:
            w.write_columns({str(k): v for k, v in table.items()})
        return path
    if columns is None:
        raise ValueError("write_csv: rows need column names (columns=...)")
    with CsvWriter(path, columns, what) as w:
        w.write_rows(table)
    return path
