"""RedBot kinematics in the sagittal plane: joint angles -> hip, knee, foot positions.

Conventions (docs/model.md#conventions, docs/model.md#the-redbot): x forward, y up, metres. Hip angle from the
downward vertical to the thigh, positive forward. Knee angle on the back of the leg,
180 deg = straight; bending swings the shin backwards, so the shin's angle from the
vertical is hip - (180 - knee). Treadmill view: both hips sit at x = 0 and move only
vertically; the lower foot is the stance foot and stands on the ground (y = 0).

Point masses (redbot_geometry.csv does not say which offset belongs to which limb; our
choice): the thigh's mass (hip servo) sits l2 = 17.5 mm below the hip along the thigh,
the shin's (knee servo) l3 = 20 mm below the knee along the shin, the pole's at the hips.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpg.errors import UserError


@dataclass(frozen=True)
class Geometry:
    thigh_m: float = 0.100
    shin_m: float = 0.100
    thigh_mass_offset_m: float = 0.0175
    shin_mass_offset_m: float = 0.020
    hip_mass_kg: float = 0.100
    thigh_mass_kg: float = 0.055
    shin_mass_kg: float = 0.031
    hip_section_m: float = 0.080  # the supporting hip section's height above the hip axis (the physics torso)


_LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}
_MASS_UNITS = {"g": 1e-3, "kg": 1.0}


def load_geometry(path: str | Path) -> Geometry:
    """Read data/thesis/redbot_geometry.csv (mm and g) into SI units."""
    import pandas as pd

    from cpg.io.tables import read_table

    # "value" is text here: rows without a symbol may hold ranges such as "0.5-3"
    df = read_table(path, ("quantity", "symbol", "value", "unit"), text=("quantity", "symbol", "value", "unit"))
    needed = ("l1", "l2", "l3", "m1", "m2", "m3")
    values = {}
    for k, row in enumerate(df.itertuples(index=False)):
        key = row.symbol.strip() if isinstance(row.symbol, str) else ""
        if not key and isinstance(row.quantity, str) and row.quantity.strip() == "hip section height":
            key = "hip_section"
        if key not in needed + ("hip_section",):
            continue
        where = f"{path}: row {k + 2} (symbol {key})"
        if key in values:
            raise UserError(f"{where}: symbol {key} is defined twice")
        value = pd.to_numeric(pd.Series([row.value]), errors="coerce").iloc[0]
        if pd.isna(value) or not np.isfinite(value):
            raise UserError(f"{where}, column 'value': {row.value!r} is not a finite number")
        units = _LENGTH_UNITS if key.startswith(("l", "hip")) else _MASS_UNITS
        if row.unit not in units:
            raise UserError(f"{where}, column 'unit': {row.unit!r} is not one of {', '.join(units)}")
        values[key] = float(value) * units[row.unit]
    missing = [k for k in needed if k not in values]
    if missing:
        raise UserError(f"{path}: missing geometry symbol(s) {', '.join(missing)}")
    return Geometry(values["l1"], values["l1"], values["l2"], values["l3"], values["m1"], values["m2"], values["m3"],
                    values.get("hip_section", Geometry.hip_section_m))  # optional row: older tables lack it


@dataclass
class Leg:
    """Positions (S, 2) of one leg's joints and point masses."""

    hip: np.ndarray
    knee: np.ndarray
    foot: np.ndarray
    thigh_mass: np.ndarray
    shin_mass: np.ndarray

    def stick(self) -> np.ndarray:
        """(S, 3, 2) hip, knee, foot: the polyline the recorder draws."""
        return np.stack([self.hip, self.knee, self.foot], axis=1)


@dataclass
class Pose:
    left: Leg
    right: Leg
    left_stance: np.ndarray  # (S,) bool: the left foot is the lower one

    @property
    def hip_height(self) -> np.ndarray:
        return self.left.hip[:, 1]


def _direction(angle_deg: np.ndarray) -> np.ndarray:
    """Unit vectors pointing down-and-forward at `angle_deg` from the downward vertical."""
    a = np.radians(angle_deg)
    return np.stack([np.sin(a), -np.cos(a)], axis=-1)


def _leg_relative(hip_deg, knee_deg, geo: Geometry):
    thigh = _direction(hip_deg)
    shin = _direction(np.asarray(hip_deg) - (180.0 - np.asarray(knee_deg)))
    knee = geo.thigh_m * thigh
    foot = knee + geo.shin_m * shin
    return knee, foot, geo.thigh_mass_offset_m * thigh, knee + geo.shin_mass_offset_m * shin


def pose(left_hip_deg, left_knee_deg, right_hip_deg, right_knee_deg, geo: Geometry = Geometry()) -> Pose:
    """Both legs' positions for angle series of equal length (degrees)."""
    arrays = [np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in
              (left_hip_deg, left_knee_deg, right_hip_deg, right_knee_deg)]
    if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 1:
        raise UserError(f"pose: the four angle series must be 1-D and equally long, got {[a.shape for a in arrays]}")
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise UserError("pose: angle series contain NaN or infinite values")
    lk, lf, lt, ls = _leg_relative(arrays[0], arrays[1], geo)
    rk, rf, rt, rs = _leg_relative(arrays[2], arrays[3], geo)
    left_stance = lf[:, 1] <= rf[:, 1]
    hip_y = -np.minimum(lf[:, 1], rf[:, 1])
    hip = np.stack([np.zeros_like(hip_y), hip_y], axis=1)

    def leg(knee, foot, thigh_mass, shin_mass):
        return Leg(hip.copy(), hip + knee, hip + foot, hip + thigh_mass, hip + shin_mass)

    return Pose(leg(lk, lf, lt, ls), leg(rk, rf, rt, rs), left_stance)
