"""Provenance of a run (flat str -> str, what MCAP metadata records allow) and its start time."""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping

from cpg.errors import UserError

#: Where a recording's data came from; each is the first segment of its topics (/sim/..., /hardware/...).
SOURCES = ("sim", "firmware", "physics", "hardware")
#: Versions recorded with every run (distribution names as pip knows them).
VERSIONED_PACKAGES = ("cpg", "numpy", "numba", "mcap", "foxglove-sdk", "rerun-sdk")


def canonical_json(value: Any, what: str) -> str:
    """Sorted keys, no spaces, no NaN: equal values give equal text (and equal hashes)."""

    def refuse(obj: Any) -> Any:
        raise UserError(f"{what}: value {obj!r} of type {type(obj).__name__} cannot be written as JSON")

    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False, default=refuse)
    except ValueError as exc:  # NaN / inf
        raise UserError(f"{what}: {exc}") from None


def config_hash(config: Any) -> str:
    """sha256 of the canonical JSON of `config` (sorted keys, no spaces): equal configs, equal hashes."""
    return hashlib.sha256(canonical_json(config, "config").encode()).hexdigest()


#: Sources whose runs happen in the world: their start is the wall clock's, never SOURCE_DATE_EPOCH.
WALL_CLOCK_SOURCES = ("hardware",)


def start_time(source: str = "sim") -> datetime:
    """The run's start: ``SOURCE_DATE_EPOCH`` (integer s since 1970, reproducible builds) if set, else now.

    A robot run (`WALL_CLOCK_SOURCES`) always gets now: when it happened is part of its record.
    """
    pinned = os.environ.get("SOURCE_DATE_EPOCH")
    if pinned is None or source in WALL_CLOCK_SOURCES:
        return datetime.now(timezone.utc)
    try:
        return datetime.fromtimestamp(int(pinned), timezone.utc)
    except (ValueError, OverflowError, OSError):
        raise UserError(f"environment variable SOURCE_DATE_EPOCH must be integer seconds since 1970, got {pinned!r}") from None


def start_ns(metadata: Mapping[str, str]) -> int:
    """The metadata's start_time as integer ns since 1970 (the epoch of every MCAP log time)."""
    iso = metadata.get("start_time")
    if iso is None:
        when = start_time()
    else:
        try:
            when = datetime.fromisoformat(iso)
        except ValueError:
            raise UserError(f"recorder: metadata start_time {iso!r} is not an ISO 8601 time") from None
        if when.tzinfo is None:
            raise UserError(f"recorder: metadata start_time {iso!r} has no time zone (write it in UTC, +00:00)")
    # integer arithmetic: whole seconds plus microseconds, no float rounding
    delta = when - datetime(1970, 1, 1, tzinfo=timezone.utc)
    return (delta.days * 86_400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args], cwd=Path(__file__).resolve().parent, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def check_source(source: str, what: str = "source") -> str:
    if source not in SOURCES:
        raise UserError(f"{what} must be one of {', '.join(SOURCES)}, got {source!r}")
    return source


def run_metadata(
    stage: str,
    config: Any = None,
    seed: int | None = None,
    extra: Mapping[str, Any] | None = None,
    *,
    source: str = "sim",
    start: datetime | None = None,
) -> dict[str, str]:
    """Provenance of one run as flat str -> str (MCAP metadata records allow nothing else).

    Keys: stage, source, config_sha256 ("none" without a config), seed ("none"), git_commit
    and git_dirty ("unknown" outside a checkout), python, version_<package> for
    `VERSIONED_PACKAGES` (dashes become underscores), start_time (ISO 8601, UTC), then
    `extra`, whose keys may not shadow these. ``start`` (timezone-aware) is the run's
    start when it is known (a robot run finalised from its journal); otherwise `start_time`.
    """
    check_source(source)
    if start is not None and (not isinstance(start, datetime) or start.tzinfo is None):
        raise UserError(f"run metadata: start must be a timezone-aware datetime, got {start!r}")
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no") if commit else None
    meta = {
        "stage": str(stage),
        "source": source,
        "config_sha256": "none" if config is None else config_hash(config),
        "seed": "none" if seed is None else str(seed),
        "git_commit": commit or "unknown",
        "git_dirty": "unknown" if status is None else ("true" if status else "false"),
        "python": platform.python_version(),
        **{f"version_{p.replace('-', '_')}": version(p) for p in VERSIONED_PACKAGES},
        "start_time": (start_time(source) if start is None else start.astimezone(timezone.utc)).isoformat(
            timespec="milliseconds"),
    }
    for key, value in (extra or {}).items():
        if not isinstance(key, str) or not key:
            raise UserError(f"run metadata: extra keys must be non-empty strings, got {key!r}")
        if key in meta:
            raise UserError(f"run metadata: extra key {key!r} would overwrite the standard field of that name")
        meta[key] = value if isinstance(value, str) else canonical_json(value, f"run metadata field {key!r}")
    return meta
