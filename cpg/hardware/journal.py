"""The run journal: every sample and event appended to CSV as it arrives, flushed each heartbeat.

The journal is what survives an abrupt end (a killed host, a pulled cable): `read_journal`
reads whatever reached the file, and `cpg.hardware.session.finalise` turns it into the MCAP
and .rrd recordings. A half-written last line (no line end) is dropped, never guessed; an
unreadable line anywhere else is refused: the journal is damaged, not torn.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpg.errors import UserError

from .protocol import JOINTS, Sample

SAMPLES_CSV = "samples.csv"
EVENTS_CSV = "events.csv"
SAMPLE_COLUMNS = (["host_time_s", "tick", "run_tick", "state", "reason", "overruns", "late_us"]
                  + [f"adc_{j}" for j in JOINTS] + [f"pulse_us_{j}" for j in JOINTS]
                  + [f"command_cdeg_{j}" for j in JOINTS] + ["spikes", "switches"])
#: the journal of a protocol v1 host (no switches column): still read, its switches are -1
SAMPLE_COLUMNS_V1 = SAMPLE_COLUMNS[:-1]
NO_SWITCHES = -1  # the sample carried no switch bits (protocol v1)
EVENT_COLUMNS = ["host_time_s", "tick", "kind", "count", "detail"]
#: event kinds; a "gap" row says `count` samples before `tick` never arrived
EVENT_KINDS = ("start", "gap", "duplicate", "reset", "watchdog", "robot_error", "stop", "stop_unconfirmed", "end",
               "retune", "params_applied", "fault")


class Journal:
    """Appends to samples.csv and events.csv in `out_dir`; OSErrors (full disk) become UserError."""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = Path(out_dir)
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self._samples = open(self.out_dir / SAMPLES_CSV, "w", newline="")
            self._events = open(self.out_dir / EVENTS_CSV, "w", newline="")
        except OSError as exc:
            raise UserError(f"{self.out_dir}: cannot write the run journal ({exc.strerror})") from None
        self._sw, self._ew = csv.writer(self._samples), csv.writer(self._events)
        self._guard(lambda: (self._sw.writerow(SAMPLE_COLUMNS), self._ew.writerow(EVENT_COLUMNS)))

    failed = False

    def _guard(self, action):
        if self.failed:
            raise UserError(f"{self.out_dir}: the run journal could not be written earlier in this run")
        try:
            action()
        except OSError as exc:
            self.failed = True
            raise UserError(f"{self.out_dir}: cannot write the run journal ({exc.strerror or exc})") from None

    def sample(self, host_time_s: float, s: Sample) -> None:
        row = [f"{host_time_s:.6f}", s.tick, s.run_tick, s.state, s.reason, s.overruns, s.late_us,
               *s.adc, *s.pulse_us, *s.command_cdeg, s.spikes, NO_SWITCHES if s.switches is None else s.switches]
        self._guard(lambda: self._sw.writerow(row))

    def event(self, host_time_s: float, tick: int, kind: str, count: int = 0, detail: str = "") -> None:
        assert kind in EVENT_KINDS, kind
        self._guard(lambda: self._ew.writerow([f"{host_time_s:.6f}", tick, kind, count, detail]))

    def flush(self) -> None:
        self._guard(lambda: (self._samples.flush(), self._events.flush()))

    def close(self) -> None:
        for f in (self._samples, self._events):
            try:
                f.close()
            except OSError:
                pass


@dataclass
class JournalData:
    samples: dict[str, np.ndarray]  # column -> (N,) array
    events: list[dict[str, str]]
    truncated_lines: int

    def __len__(self) -> int:
        return len(self.samples["tick"])

    def gaps(self) -> list[dict[str, str]]:
        return [e for e in self.events if e["kind"] == "gap"]


def _journal_rows(path: Path, header: list[str], *older: list[str]):
    """The header (`header` or one of the `older` ones) and the (line number, cells or None if unreadable,
    is it a torn last line) of each data row.

    A torn last line has no line end: the write that the run's end cut short."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise UserError(f"{path.parent}: cannot read the run journal ({exc.strerror})") from None
    lines = raw.splitlines(keepends=True)

    def cells(line: bytes):
        try:
            return next(csv.reader([line.decode("utf-8")]), [])
        except (UnicodeDecodeError, csv.Error):
            return None

    found = cells(lines[0]) if lines else None
    if found != header and found not in older:
        raise UserError(f"{path}: not a hardware run journal (header differs)")
    return found, [(n, cells(line), n == len(lines) and not line.endswith(b"\n")) for n, line in enumerate(lines[1:], start=2)]


def _bad_line(path: Path, n: int, why: str) -> UserError:
    return UserError(f"{path}: line {n}: {why}; only a torn last line (the write an abrupt end cut short) "
                     "is dropped, so the journal is damaged (nothing recorded)")


def read_journal(out_dir: Path) -> JournalData:
    """The journal's samples and events; a torn last line of either file is dropped (`truncated_lines`)."""
    out_dir = Path(out_dir)
    rows, bad = [], 0
    samples_path, events_path = out_dir / SAMPLES_CSV, out_dir / EVENTS_CSV
    header, rows_read = _journal_rows(samples_path, SAMPLE_COLUMNS, SAMPLE_COLUMNS_V1)
    width = len(header)
    for n, line, last in rows_read:
        if last:  # torn: even if it parses, its last number may be cut short
            bad += 1
            continue
        try:
            if line is None or len(line) != width:
                raise ValueError("not UTF-8 CSV" if line is None else f"{len(line)} cells for {width} columns")
            rows.append((float(line[0]), *(int(v) for v in line[1:])) + ((NO_SWITCHES,) if width < len(SAMPLE_COLUMNS) else ()))
        except ValueError as exc:
            raise _bad_line(samples_path, n, f"unreadable sample ({exc})") from None
    events = []
    for n, line, last in _journal_rows(events_path, EVENT_COLUMNS)[1]:
        if last:
            bad += 1
        elif line is not None and len(line) == len(EVENT_COLUMNS) and line[2] in EVENT_KINDS:
            events.append(dict(zip(EVENT_COLUMNS, line)))
        else:
            raise _bad_line(events_path, n, f"unreadable event {','.join(line or [])[:60]!r}")
    columns = list(zip(*rows)) if rows else [()] * len(SAMPLE_COLUMNS)
    samples = {}
    for name, values in zip(SAMPLE_COLUMNS, columns):
        dtype = np.float64 if name == "host_time_s" else (np.uint64 if name == "spikes" else np.int64)
        samples[name] = np.array(values, dtype=dtype)
    return JournalData(samples, events, bad)
