"""Glue for the Snakemake scripts: logging to the rule's log file, progress on the console, thread count.

Every `workflow/scripts/*.py` starts with ``log = setup(snakemake)``:

- stdout and stderr go to the rule's log;
- ``log(message)`` writes a time-stamped line there and the same line, prefixed with the
  job (rule and wildcards), to the console Snakemake runs in, so a long job shows one line
  per generation or target as it goes (``log(message, console_too=False)``: the log only);
- every line also goes to ``logs/runs/<run id>/<the rule's log path>``, a copy that the
  next run does not overwrite (the run id is ``CPG_RUN_ID``, set once per Snakemake
  invocation in workflow/rules/common.smk: UTC start time and process id);
- numba uses the rule's threads.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, TextIO

RUN_ID_VARIABLE = "CPG_RUN_ID"
RUNS_DIR = Path("logs") / "runs"


class _Tee:
    """A text stream writing to several (the rule's log and its per-run copy)."""

    def __init__(self, *streams: TextIO) -> None:
        self.streams = streams

    def write(self, text: str) -> int:
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self) -> None:
        for stream in self.streams:
            stream.flush()

    def isatty(self) -> bool:
        return False


def run_log_path(log_path: str | Path, run_id: str | None = None) -> Path | None:
    """Where this run keeps its copy of a rule's log (None outside a Snakemake run with a run id)."""
    run_id = run_id if run_id is not None else os.environ.get(RUN_ID_VARIABLE)
    if not run_id:
        return None
    log_path = Path(log_path)
    inner = log_path.relative_to("logs") if log_path.parts[:1] == ("logs",) else Path(*log_path.parts[-2:])
    return RUNS_DIR / run_id / inner


def job_label(smk: Any) -> str:
    """The rule and its wildcards, e.g. ``stage2_phase_sweep[sweep=phase_1hz]``."""
    wildcards = dict(getattr(smk, "wildcards", {}) or {})
    inner = ",".join(f"{k}={v}" for k, v in wildcards.items())
    return f"{smk.rule}[{inner}]" if inner else str(smk.rule)


def setup(smk: Any, console: TextIO | None = None) -> Callable[..., None]:
    console = console if console is not None else sys.__stderr__
    logged_to_file = bool(smk.log)
    if logged_to_file:
        streams = [open(smk.log[0], "w", buffering=1)]
        copy = run_log_path(smk.log[0])
        if copy is not None:
            copy.parent.mkdir(parents=True, exist_ok=True)
            streams.append(open(copy, "w", buffering=1))
        sys.stdout = sys.stderr = _Tee(*streams)
    import numba

    numba.set_num_threads(max(1, min(int(smk.threads), numba.config.NUMBA_NUM_THREADS)))
    start = time.perf_counter()
    label = job_label(smk)

    def log(message: str, *, console_too: bool = True) -> None:
        line = f"[{time.perf_counter() - start:8.2f} s] {message}"
        print(line, flush=True)
        if console_too and logged_to_file and console is not None:
            console.write(f"{label} {line}\n")
            console.flush()

    return log


def job_seconds(benchmark_path: str | Path) -> float:
    """Wall time of one job from its Snakemake benchmark file (column s).

    Job times live there, not in the results, so that two runs of one config give the same bytes.
    """
    with open(benchmark_path) as fh:
        header, row = fh.readline().rstrip("\n").split("\t"), fh.readline().rstrip("\n").split("\t")
    return float(row[header.index("s")])
