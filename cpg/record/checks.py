"""Argument checks shared by every log_* call: one-line errors naming the topic, nothing written."""

from __future__ import annotations

import re
from typing import Any, Sequence

import numpy as np

from cpg.errors import UserError

TOPIC_SEGMENT = re.compile(r"^[A-Za-z0-9_]+$")


def times(t_s: Any, what: str) -> tuple[np.ndarray, np.ndarray]:
    """(seconds as float64, ns since the run start as int64) after checking they are finite, >= 0, non-decreasing."""
    t = np.asarray(t_s, dtype=np.float64)
    if t.ndim != 1:
        raise UserError(f"{what}: times must be a 1-D array, got shape {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t) | (t < 0))
    if len(bad):
        raise UserError(f"{what}: time {t[bad[0]]!r} at index {bad[0]} is not a finite number of seconds >= 0")
    back = np.flatnonzero(np.diff(t) < 0)
    if len(back):
        k = back[0] + 1
        raise UserError(f"{what}: times go backwards at index {k} ({t[k - 1]!r} -> {t[k]!r} s)")
    return t, np.rint(t * 1e9).astype(np.int64)


def finite_array(values: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != shape:
        raise UserError(f"{what}: expected shape {shape} (samples x series), got {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        raise UserError(f"{what}: value {arr[tuple(bad[0])]!r} at index {tuple(int(i) for i in bad[0])} is not finite")
    return arr


def series_names(names: Sequence[str], what: str) -> list[str]:
    names = list(names)
    for name in names:
        if not isinstance(name, str) or not name:
            raise UserError(f"{what}: every name must be a non-empty string, got {name!r}")
        if name == "t":
            raise UserError(f"{what}: 't' is the time field of every message and cannot name a series")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise UserError(f"{what}: name(s) {', '.join(map(repr, dup))} given more than once")
    if not names:
        raise UserError(f"{what}: no series given")
    return names
