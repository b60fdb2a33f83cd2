"""The fitness' target: one period of a human joint, time-scaled to the controller's frequency."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cpg.errors import UserError
from cpg.gait import GaitCycle, sample_cycle
from cpg.protocols.human.network import JOINTS


@dataclass(frozen=True)
class Target:
    """One period of a human joint, time-scaled to the controller's frequency."""

    joint: str
    leg: str
    frequency_hz: float
    t_s: np.ndarray  # (n,) k / (n f)
    angle_deg: np.ndarray  # (n,)

    @property
    def period_s(self) -> float:
        return 1.0 / self.frequency_hz

    @property
    def n(self) -> int:
        return len(self.t_s)

    @property
    def range_deg(self) -> tuple[float, float]:
        return float(self.angle_deg.min()), float(self.angle_deg.max())


def samples_per_period(frequency_hz: float, spacing_s: float) -> int:
    """n = round(period / spacing): 1.5 Hz and 10 ms give the thesis' 67."""
    if not (math.isfinite(spacing_s) and spacing_s > 0):
        raise UserError(f"human: sample spacing must be > 0 s, got {spacing_s!r}")
    n = int(round(1.0 / (frequency_hz * spacing_s)))
    if n < 4:
        raise UserError(f"human: {spacing_s:g} s spacing leaves {n} samples per {1 / frequency_hz:g} s period (need >= 4)")
    return n


def make_target(cycle: GaitCycle, leg: str, joint: str, frequency_hz: float, spacing_s: float) -> Target:
    """The fitness' target: `leg`'s `joint` over one period at `frequency_hz`, n samples."""
    if joint not in JOINTS:
        raise UserError(f"human: joint {joint!r} is not one of {', '.join(JOINTS)}")
    n = samples_per_period(frequency_hz, spacing_s)
    t, angle = sample_cycle(cycle, frequency_hz, n, leg, joint)
    return Target(joint=joint, leg=leg, frequency_hz=float(frequency_hz), t_s=t, angle_deg=angle)
