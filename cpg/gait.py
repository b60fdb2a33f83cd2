"""Human gait data -> one closed gait cycle in RedBot conventions (docs/model.md#conventions).

Input: a joint-angle time series (``data/gait/*_timeseries.csv``: hip and knee flexion
per leg, degrees) and its foot-strike events. A stride is one foot strike of the
reference leg to the next; every complete stride is resampled on the same phase grid
(cubic spline through the samples) and the strides are averaged, both legs at the same
instants. RedBot conventions: hip positive forward (flexion), knee 180 deg = straight,
so ``knee = 180 - knee_flexion``. The default hip column is the pelvis-relative hip
flexion (GaitLab's HIP FLEXEXT analogue); the robot's pelvis cannot tilt, so for the
robot it is also the angle from the vertical.

Closing the cycle: an averaged stride does not end exactly where it starts (up to
1.5 deg at the knee). We subtract the linear drift ``(y(1) - y(0)) * phase`` so the end
meets the start, then store phases 0 .. 1 exclusive of 1. `sample_cycle` interpolates
with a periodic cubic spline, so value, slope and curvature are continuous across the
seam. See docs/gait.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from cpg.errors import UserError
from cpg.io.csv import write_csv
from cpg.io.tables import read_events, read_numeric_csv

LEGS = ("left", "right")
JOINTS = ("hip", "knee")
SIDE = {"left": "l", "right": "r"}
#: Source column of each RedBot hip angle choice ({s} is l or r).
HIP_SOURCES = {
    "hip_flexion": "hip_flexion_{s}_deg",
    "thigh_from_vertical": "thigh_from_vertical_{s}_deg",
}
KNEE_SOURCE = "knee_flexion_{s}_deg"
TIME_COLUMN = "time_s"
EVENT_COLUMNS = ("time_s", "leg", "event")
FOOT_STRIKE = "foot_strike"
ANGLE_COLUMNS = tuple(f"{leg}_{joint}_deg" for leg in LEGS for joint in JOINTS)
CYCLE_COLUMNS = ("phase", "time_s") + ANGLE_COLUMNS
#: Knee angle of a straight leg in the RedBot convention.
STRAIGHT_KNEE_DEG = 180.0


def read_foot_strikes(path: str | Path, leg: str) -> np.ndarray:
    """Sorted foot-strike times (s) of `leg` from an events CSV (time_s, leg, event)."""
    events = read_events(path, EVENT_COLUMNS, LEGS)
    return np.asarray([t for _, t, who, event in events if who == leg and event == FOOT_STRIKE])


@dataclass(frozen=True)
class GaitCycle:
    """One closed gait cycle: ``angles[f"{leg}_{joint}_deg"]`` on a uniform phase grid [0, 1)."""

    phase: np.ndarray
    stride_s: float
    angles: Mapping[str, np.ndarray]

    @property
    def time_s(self) -> np.ndarray:
        return self.phase * self.stride_s

    def column(self, leg: str, joint: str) -> np.ndarray:
        key = f"{leg}_{joint}_deg"
        if key not in self.angles:
            raise UserError(f"no gait column {key!r}; legs are {', '.join(LEGS)}, joints {', '.join(JOINTS)}")
        return self.angles[key]

    def table(self) -> dict[str, np.ndarray]:
        """Columns in `CYCLE_COLUMNS` order, ready for a CSV."""
        return {"phase": self.phase, "time_s": self.time_s, **{c: self.angles[c] for c in ANGLE_COLUMNS}}


@dataclass(frozen=True)
class GaitIngest:
    """A cycle and how it was made: the strides it averages and the drift removed at the seam."""

    cycle: GaitCycle
    stride_starts_s: np.ndarray  # (K,) reference-leg foot strikes that start a complete stride
    stride_times_s: np.ndarray  # (K,)
    strides: Mapping[str, np.ndarray]  # column -> (K, N + 1) per-stride angles on phase 0..1 inclusive
    seam_drift_deg: Mapping[str, float]  # column -> mean stride's y(1) - y(0), removed by closing


def redbot_angles(series: Mapping[str, np.ndarray], hip_angle: str = "hip_flexion") -> dict[str, np.ndarray]:
    """Human columns -> RedBot joint angles: hip as is (flexion +), knee = 180 - knee flexion."""
    if hip_angle not in HIP_SOURCES:
        raise UserError(f"gait hip_angle {hip_angle!r} is not one of {', '.join(HIP_SOURCES)}")
    out = {}
    for leg in LEGS:
        s = SIDE[leg]
        out[f"{leg}_hip_deg"] = np.asarray(series[HIP_SOURCES[hip_angle].format(s=s)], dtype=float)
        out[f"{leg}_knee_deg"] = STRAIGHT_KNEE_DEG - np.asarray(series[KNEE_SOURCE.format(s=s)], dtype=float)
    return out


def source_columns(hip_angle: str) -> list[str]:
    """Columns a time series must have for `ingest_gait`."""
    if hip_angle not in HIP_SOURCES:
        raise UserError(f"gait hip_angle {hip_angle!r} is not one of {', '.join(HIP_SOURCES)}")
    return [TIME_COLUMN] + [p.format(s=SIDE[leg]) for leg in LEGS for p in (HIP_SOURCES[hip_angle], KNEE_SOURCE)]


def close_cycle(y: np.ndarray) -> np.ndarray:
    """Remove the linear drift of samples on phase 0..1 inclusive so that y[-1] == y[0]."""
    phase = np.linspace(0.0, 1.0, len(y))
    return y - (y[-1] - y[0]) * phase


def ingest_gait(
    series_path: str | Path,
    events_path: str | Path,
    *,
    reference_leg: str = "left",
    hip_angle: str = "hip_flexion",
    samples_per_cycle: int = 100,
) -> GaitIngest:
    """Average every complete stride of `reference_leg` into one closed cycle (both legs)."""
    if reference_leg not in LEGS:
        raise UserError(f"gait reference_leg {reference_leg!r} is not one of {', '.join(LEGS)}")
    if samples_per_cycle < 4:
        raise UserError(f"gait samples_per_cycle must be at least 4, got {samples_per_cycle}")
    # regular steps: a gap inside a stride would be bridged by the spline without a trace
    series = read_numeric_csv(series_path, source_columns(hip_angle), regular=True)
    t = series[TIME_COLUMN]
    if len(t) < 4:
        raise UserError(
            f"{series_path}: column {TIME_COLUMN!r} has {len(t)} data row(s); a stride needs at least 4 samples"
        )
    strikes = read_foot_strikes(events_path, reference_leg)
    inside = strikes[(strikes >= t[0]) & (strikes <= t[-1])]
    if len(inside) < 2:
        raise UserError(
            f"{series_path}: column {TIME_COLUMN!r} (rows 2-{len(t) + 1}, {t[0]:g} .. {t[-1]:g} s) holds fewer "
            f"samples than one full {reference_leg} stride: {len(inside)} {reference_leg} foot strike(s) of "
            f"{events_path} fall inside it, a stride needs 2"
        )
    starts, ends = inside[:-1], inside[1:]
    grid = np.linspace(0.0, 1.0, samples_per_cycle + 1)
    angles = redbot_angles(series, hip_angle)
    from scipy.interpolate import CubicSpline  # here, not at the top: the import costs ~0.7 s in every job

    strides = {}
    for col, y in angles.items():
        spline = CubicSpline(t, y)
        strides[col] = np.stack([spline(t0 + grid * (t1 - t0)) for t0, t1 in zip(starts, ends)])
    mean = {col: s.mean(axis=0) for col, s in strides.items()}
    cycle = GaitCycle(
        phase=grid[:-1].copy(),
        stride_s=float(np.mean(ends - starts)),
        angles={col: close_cycle(m)[:-1] for col, m in mean.items()},
    )
    return GaitIngest(
        cycle=cycle,
        stride_starts_s=starts,
        stride_times_s=ends - starts,
        strides=strides,
        seam_drift_deg={col: float(m[-1] - m[0]) for col, m in mean.items()},
    )


def write_cycle(cycle: GaitCycle, path: str | Path) -> None:
    """The cycle table as CSV (floats as repr, so `read_cycle` gets the same bits back)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv(cycle.table(), path, columns=CYCLE_COLUMNS, what="gait cycle CSV")


def read_cycle(path: str | Path) -> GaitCycle:
    """Load a cycle table written by `write_cycle`; the phase must be the uniform grid k/N."""
    cols = read_numeric_csv(path, CYCLE_COLUMNS, time_column="phase")
    phase = cols["phase"]
    n = len(phase)
    if n < 4:
        raise UserError(f"{path}: a gait cycle needs at least 4 rows, found {n}")
    bad = np.flatnonzero(np.abs(phase - np.arange(n) / n) > 1e-9)
    if len(bad):
        raise UserError(f"{path}: row {bad[0] + 2}, column 'phase': {phase[bad[0]]:g} is not {bad[0]}/{n} (phase must be uniform on [0, 1))")
    stride_s = float(cols["time_s"][1] / phase[1])
    return GaitCycle(phase=phase, stride_s=stride_s, angles={c: cols[c] for c in ANGLE_COLUMNS})


def sample_cycle(
    cycle: GaitCycle, frequency_hz: float, n: int, leg: str, joint: str, *, start_phase: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """One period of a joint's angle time-scaled to `frequency_hz`, at n uniform instants.

    Returns (t, angle): ``t[k] = k / (n f)`` for k = 0 .. n-1 (the period's end, which
    equals its start, is excluded) and the angle (deg, RedBot convention) at phase
    ``start_phase + k / n``, read from a periodic cubic spline through the cycle.
    """
    if not (math.isfinite(frequency_hz) and frequency_hz > 0):
        raise UserError(f"gait frequency must be > 0 Hz, got {frequency_hz!r}")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise UserError(f"number of gait samples must be a positive integer, got {n!r}")
    from scipy.interpolate import CubicSpline  # here, not at the top: the import costs ~0.7 s in every job

    y = cycle.column(leg, joint)
    spline = CubicSpline(np.append(cycle.phase, 1.0), np.append(y, y[0]), bc_type="periodic")
    k = np.arange(n)
    return k / (n * frequency_hz), spline((start_phase + k / n) % 1.0)


__all__ = [
    "GaitCycle",
    "GaitIngest",
    "ingest_gait",
    "read_cycle",
    "write_cycle",
    "sample_cycle",
    "close_cycle",
    "redbot_angles",
    "read_foot_strikes",
]
