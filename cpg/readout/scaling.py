"""Filtered spike signal -> joint command: the frozen asymmetric scale and the joint limits.

Calibration happens once, at design time, on a window of a run (`calibrate`): the
positive half-wave is divided by the window's maximum, the negative one by |minimum|,
so the window's extremes land on the ends of `range_deg`. After that the divisors are
constants of the controller (`apply_scale`), whatever the signal does later; a command
outside the joint's mechanical limits is clamped (`clamp`), and the clamps are counted.
Every backend (reference, numba, generated C) evaluates exactly these expressions, in
this order, so their results agree bit for bit in float64.
"""

from __future__ import annotations

import numpy as np


def calibrate(reference: np.ndarray, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """(positive, negative) divisors from a calibration window (members along other axes).

    A half-wave that never occurs in the window gets divisor 1 (its end of the range is
    then only reached by a signal of size 1).
    """
    ref = np.asarray(reference, dtype=np.float64)
    return divisors(np.max(ref, axis=axis), np.min(ref, axis=axis))


def divisors(top, bottom) -> tuple[np.ndarray, np.ndarray]:
    """`calibrate` from the window's extremes (its maximum, its minimum) found elsewhere."""
    top = np.asarray(top, dtype=np.float64)
    bottom = -np.asarray(bottom, dtype=np.float64)
    top = np.where(top > 0, top, 1.0)
    bottom = np.where(bottom > 0, bottom, 1.0)
    if top.ndim == 0:
        return float(top), float(bottom)
    return top, bottom


def apply_scale(y, lo, hi, positive, negative):
    """lo + half + half * (y / divisor), half = (hi - lo) / 2, divisor by the sign of y."""
    half = (hi - lo) / 2.0
    return lo + half + half * np.where(y >= 0, y / positive, y / negative)


def clamp(angle, limit_lo, limit_hi):
    """(command, clamped): the angle held inside the joint limits, and where that changed it."""
    command = np.minimum(np.maximum(angle, limit_lo), limit_hi)
    return command, command != angle
