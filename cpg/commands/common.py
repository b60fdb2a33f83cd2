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
import contextlib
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


#: The arithmetic a controller runs in, one name for every command (`cpg angles`, `cpg firmware export`,
#: `cpg hw`): float64 (the reference), float32 (single precision), fixed (the firmware's int32 fixed point).
NUMBER_FORMATS = ("float64", "float32", "fixed")


class DeprecatedAlias(argparse.Action):
    """An old option name kept for users' scripts: stores into the new option's dest and says so on stderr.

    Hidden from ``--help`` (the new option's help names it); one line per use:
    ``cpg: --dtype is deprecated, use --number-format``.
    """

    def __init__(self, option_strings, dest, new_option: str, **kwargs):
        self.new_option = new_option
        kwargs.setdefault("help", argparse.SUPPRESS)
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        import sys

        print(f"cpg: {option_string} is deprecated, use {self.new_option}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_renamed_argument(parser: argparse.ArgumentParser, new: str, old: str | list[str], *, help: str,
                         required: bool = False, **kwargs) -> argparse.Action:
    """``new`` with the old spelling(s) ``old`` accepted as deprecated aliases (see `DeprecatedAlias`).

    A required option stays required whichever spelling is given: `check_required_renamed` after parsing
    (the `cpg` parser calls it) reports it missing under its new name.
    """
    olds = [old] if isinstance(old, str) else list(old)
    shown = ", ".join(olds)
    action = parser.add_argument(new, help=f"{help} ({shown}: deprecated alias{'es' if len(olds) > 1 else ''})",
                                 **kwargs)
    action.required_renamed = required
    alias_kwargs = {k: v for k, v in kwargs.items() if k in ("type", "choices", "metavar")}
    parser.add_argument(*olds, dest=action.dest, action=DeprecatedAlias, new_option=new, default=argparse.SUPPRESS,
                        **alias_kwargs)
    return action


def check_required_renamed(parser: argparse.ArgumentParser, namespace: argparse.Namespace) -> None:
    """argparse's "required" for the options `add_renamed_argument` made (it cannot see through an alias)."""
    missing = [a.option_strings[0] for a in parser._actions
               if getattr(a, "required_renamed", False) and getattr(namespace, a.dest, None) is None]
    if missing:
        parser.error(f"the following arguments are required: {', '.join(missing)}")


def add_number_format_argument(parser: argparse.ArgumentParser, old: str, *, default: str | None, help: str) -> None:
    """``--number-format {float64,float32,fixed}`` (was ``old``), the same name in every command."""
    add_renamed_argument(parser, "--number-format", old, choices=NUMBER_FORMATS, default=default,
                         required=default is None, help=help)


#: ``spikes.csv`` of every command, one row per spike in time, then network order: the update (step k,
#: counted from the start of the run), its time k*h in s, and the neuron's name as in the network file.
SPIKE_COLUMNS = ("step", "time_s", "neuron")


def spike_rows(steps, neurons, names, h: float) -> dict:
    """The `SPIKE_COLUMNS` of spikes at update `steps` of neurons `neurons` (0-based indices into `names`)."""
    import numpy as np

    steps = np.asarray(steps, dtype=np.int64)
    return {"step": steps, "time_s": steps * h, "neuron": np.asarray(names, dtype=object)[np.asarray(neurons, dtype=np.int64)]}


def _positive(text: str, quantity: str, unit: str) -> float:
    """A finite number > 0 for an argparse type; anything else is a usage error naming the quantity."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {quantity}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 {unit}, got {text!r}")
    return value


def positive_seconds(text: str) -> float:
    """argparse type: a finite number of seconds > 0 (``1e6``, ``0.5``); anything else is a usage error."""
    return _positive(text, "a number of seconds", "s")


def positive_hz(text: str) -> float:
    """argparse type: a finite frequency > 0 Hz."""
    return _positive(text, "a frequency in Hz", "Hz")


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


#: Output directories this process created (`make_output_dir`): a failed command removes them again if empty.
_created_dirs: list[Path] = []


def make_output_dir(out: Path, option: str = "--out") -> Path:
    """Create the (checked) output directory, one level only."""
    existed = out.exists()
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {out}: cannot create directory ({exc.strerror or exc})") from None
    if not existed:
        _created_dirs.append(out)
    return out


def forget_created_dirs(*, remove_empty: bool) -> None:
    """After a command: on failure remove the output directories it made that are still empty.

    A run that fails after its checks (a network that diverges at step 1384) leaves no empty
    ``--out`` behind, as one refused before any work does; a directory holding files stays.
    """
    while _created_dirs:
        path = _created_dirs.pop()
        if remove_empty:
            try:
                path.rmdir()
            except OSError:
                pass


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
    """Progress on stderr for any command that runs longer than `delay_s` (the one helper every command uses).

    On a terminal: a one-line bar rewritten in place at most every `interval_s`, erased when the run
    ends or fails. Elsewhere (a log file, a pipe): a plain line every `log_interval_s`, so a log
    shows a long run is alive without filling up. Nothing at all for a run shorter than `delay_s`.
    """

    def __init__(self, total: int, label: str, *, stream=None, delay_s: float = 2.0, interval_s: float = 0.2,
                 log_interval_s: float = 10.0, enabled: bool | None = None):
        import sys
        import time

        self._time = time.monotonic
        self.stream = sys.stderr if stream is None else stream
        self.total = max(int(total), 1)
        self.label = label
        self.delay_s = delay_s
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.tty = bool(isatty()) if enabled is None else enabled
        self.enabled = True
        self.interval_s = interval_s if self.tty else log_interval_s
        self.start = self._time()
        self._last = -math.inf
        self.shown = False

    def _text(self, done: int) -> str:
        elapsed = self._time() - self.start
        frac = min(done / self.total, 1.0)
        eta = elapsed * (1 - frac) / frac if frac > 0 else math.inf
        eta_text = f"{eta:.0f} s left" if math.isfinite(eta) else "..."
        if not self.tty:
            return f"{self.label}: {100 * frac:.0f} %, {elapsed:.0f} s, {eta_text}"
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        return f"{self.label} [{bar}] {100 * frac:5.1f} % {eta_text}"

    def __call__(self, done: int) -> None:
        now = self._time()
        if now - self.start < self.delay_s or (now - self._last < self.interval_s and (done < self.total or not self.tty)):
            return
        self._last = now
        if self.tty:
            self.stream.write(f"\r{self._text(done)}   ")
        else:
            self.stream.write(self._text(done) + "\n")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown and self.tty:
            self.stream.write("\r" + " " * 79 + "\r")
            self.stream.flush()
        self.shown = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @staticmethod
    def text(stream=None, log_interval_s: float = 5.0):
        """A callback for work that words its own progress (the hardware session's "\\r..." lines).

        On a terminal each text is written as given (it rewrites its line); in a log the text,
        stripped, at most every `log_interval_s`.
        """
        import sys
        import time

        stream = sys.stderr if stream is None else stream
        if getattr(stream, "isatty", lambda: False)():
            return lambda text: (stream.write(text), stream.flush())
        last = [-math.inf]

        def every(text: str) -> None:
            now = time.monotonic()
            if text.strip() and now - last[0] >= log_interval_s:
                last[0] = now
                stream.write(text.strip() + "\n")
                stream.flush()

        return every

    @staticmethod
    @contextlib.contextmanager
    def status(label: str, *, stream=None, delay_s: float = 2.0):
        """One line naming a step that reports no progress of its own (writing a recording), if it takes > `delay_s`."""
        import sys
        import threading
        import time

        stream = sys.stderr if stream is None else stream
        tty = bool(getattr(stream, "isatty", lambda: False)())
        start = time.monotonic()
        shown = threading.Event()

        def show() -> None:
            stream.write(f"\r{label} ..." if tty else f"{label} ...\n")
            stream.flush()
            shown.set()

        timer = threading.Timer(delay_s, show)
        timer.daemon = True
        timer.start()
        ok = False
        try:
            yield
            ok = True
        finally:
            timer.cancel()
            timer.join()
            if shown.is_set() and (ok or tty):  # a failure: the error line follows (on a terminal, in its place)
                text = f"{label}: done in {time.monotonic() - start:.0f} s" if ok else ""
                stream.write(f"\r{text:<79}" + ("\n" if ok else "\r") if tty else text + "\n")
                stream.flush()
