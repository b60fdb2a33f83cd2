"""What a re-tuning run did (issue 23 item 3): the run cut at each PARAMS_APPLIED, and per piece the gait's
period as the potentiometers measured it (the left hip's upward crossings of its mid angle) beside the
period its commands had; both from the journal alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import protocol as p
from .journal import read_journal
from .plan import TICK_S


def _period_s(x: np.ndarray) -> float:
    mid = (np.max(x) + np.min(x)) / 2
    up = np.flatnonzero((x[:-1] < mid) & (mid <= x[1:]))
    return float(np.median(np.diff(up)) * TICK_S) if len(up) > 2 else float("nan")


def retune_pieces(run_dir: str | Path) -> list[dict]:
    """One row per parameter-set piece: set, first and last run tick, measured and commanded period (s)."""
    data = read_journal(Path(run_dir))
    s = data.samples
    running = s["state"] == p.STATE_CPG
    tick = np.asarray(s["run_tick"])[running]
    measured = p.adc_to_deg(np.asarray(s["adc_left_hip"])[running].astype(float), 0)
    commanded = np.asarray(s["command_cdeg_left_hip"])[running] / 100.0
    cuts = [(0, 0)] + [(int(e["detail"].rsplit(" ", 1)[1]), int(e["count"])) for e in data.events if e["kind"] == "params_applied"]
    rows = []
    for k, (first, slot) in enumerate(cuts):
        last = cuts[k + 1][0] - 1 if k + 1 < len(cuts) else int(tick.max()) if len(tick) else -1
        keep = (tick >= first) & (tick <= last)
        rows.append({"param_set": slot, "from_s": first * TICK_S, "to_s": (last + 1) * TICK_S,
                     "measured_period_s": _period_s(measured[keep]), "commanded_period_s": _period_s(commanded[keep])})
    return rows
