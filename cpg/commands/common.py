"""Options and checks shared by every `cpg` sub-command (one behaviour for all of them).

Recordings: every command that simulates records the run as MCAP and rerun .rrd, by
default next to its outputs (``OUT/<stem>.mcap``, ``OUT/<stem>.rrd``); ``--mcap FILE`` /
``--rrd FILE`` put them elsewhere, ``--no-record`` skips both.

Outputs: nothing is created silently. ``--out DIR`` is created if missing, but only as the
last path component (its parent must exist, as with ``mkdir``); every output file's
directory must exist. These checks run before any work, so a typo costs nothing.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

from cpg.errors import UsageError


def add_output_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory (created if missing; its parent must exist)")


def add_recording_arguments(parser: argparse.ArgumentParser) -> None:
    """``--mcap FILE``, ``--rrd FILE``, ``--no-record``: the same for every command."""
    group = parser.add_argument_group("recordings (default: OUT/<command>.mcap and OUT/<command>.rrd)")
    group.add_argument("--mcap", metavar="FILE", help="write the MCAP recording (Foxglove) to FILE")
    group.add_argument("--rrd", metavar="FILE", help="write the rerun .rrd recording to FILE")
    group.add_argument("--no-record", action="store_true", help="write no recordings")


def positive_seconds(text: str) -> float:
    """argparse type: a finite number of seconds > 0 (``1e6``, ``0.5``); anything else is a usage error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 s, got {text!r}")
    return value


def nonnegative_seconds(text: str) -> float:
    """argparse type: a finite number of seconds >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0 s, got {text!r}")
    return value


@dataclass(frozen=True)
class Recordings:
    """Where a command writes its recordings; None = not written."""

    mcap: Path | None
    rrd: Path | None

    @property
    def any(self) -> bool:
        return self.mcap is not None or self.rrd is not None

    def paths(self) -> list[Path]:
        return [p for p in (self.mcap, self.rrd) if p is not None]


def output_dir(out: str | Path, option: str = "--out") -> Path:
    """Check (without creating anything) that `out` is a directory or can be made as one level."""
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise UsageError(f"{option} {out}: exists and is not a directory")
        return out
    _parent_must_exist(out, option)
    return out


def _parent_must_exist(path: Path, option: str) -> None:
    parent = path.parent
    if parent.is_dir():
        return
    if parent.exists():
        raise UsageError(f"{option} {path}: {parent} is not a directory")
    raise UsageError(f"{option} {path}: directory {parent} does not exist (create it first)")


def make_output_dir(out: Path, option: str = "--out") -> Path:
    """Create the (checked) output directory, one level only."""
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {out}: cannot create directory ({exc.strerror or exc})") from None
    return out


def output_file(path: str | Path, option: str, out: Path | None = None) -> Path:
    """Check that an output file's directory exists (or is the output directory about to be made)."""
    path = Path(path)
    parent = path.parent
    if path.exists() and path.is_dir():
        raise UsageError(f"{option} {path}: is a directory, expected a file name")
    if out is None or parent.resolve() != out.resolve():
        _parent_must_exist(path, option)
    return path


def recordings(args: argparse.Namespace, out: Path, stem: str) -> Recordings:
    """The recording paths the options ask for (defaults inside `out`), checked before any work."""
    if args.no_record:
        given = [f"--{k}" for k in ("mcap", "rrd") if getattr(args, k)]
        if given:
            raise UsageError(f"--no-record contradicts {' and '.join(given)}: give one or the other")
        return Recordings(None, None)
    mcap = output_file(args.mcap, "--mcap", out) if args.mcap else out / f"{stem}.mcap"
    rrd = output_file(args.rrd, "--rrd", out) if args.rrd else out / f"{stem}.rrd"
    if mcap.resolve() == rrd.resolve():
        raise UsageError(f"--mcap and --rrd name the same file {mcap}")
    return Recordings(mcap, rrd)


class Progress:
    """A one-line progress bar on stderr for runs longer than a few seconds.

    Shown only on a terminal (logs and pipes stay clean) and only once `delay_s` has passed;
    rewritten in place at most every `interval_s`; erased when the run ends or fails.
    """

    def __init__(self, total: int, label: str, *, stream=None, delay_s: float = 2.0, interval_s: float = 0.2,
                 enabled: bool | None = None):
        import sys
        import time

        self._time = time.monotonic
        self.stream = sys.stderr if stream is None else stream
        self.total = max(int(total), 1)
        self.label = label
        self.delay_s = delay_s
        self.interval_s = interval_s
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.enabled = bool(isatty()) if enabled is None else enabled
        self.start = self._time()
        self._last = -math.inf
        self.shown = False

    def __call__(self, done: int) -> None:
        if not self.enabled:
            return
        now = self._time()
        elapsed = now - self.start
        if elapsed < self.delay_s or (now - self._last < self.interval_s and done < self.total):
            return
        self._last = now
        frac = min(done / self.total, 1.0)
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        eta = elapsed * (1 - frac) / frac if frac > 0 else math.inf
        eta_text = f"{eta:.0f} s left" if math.isfinite(eta) else "..."
        self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f} % {eta_text}   ")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * 79 + "\r")
            self.stream.flush()
            self.shown = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
