"""How a network's connection weights fit fixed-point integers (int32 headroom, int16 levels)."""

from __future__ import annotations

import numpy as np

from cpg.errors import UserError
from cpg.model.network import Network


def coupling_ranges(net: Network) -> dict[str, float]:
    """Largest |weight| against int32, and the precision left when scaled into int16.

    Raises `UserError` for a network without non-zero weights (there is nothing to scale).

    Scaling every weight by 32767 / max|w| fits them into 16 bits; the smallest weight
    then keeps round(|w_min| * scale) levels, so its relative quantisation error is
    about 0.5 / that.
    """
    w = np.abs([c.weight for c in net.connections if c.weight != 0])
    if w.size == 0:
        raise UserError(f"{net.name}: coupling ranges need at least one non-zero connection weight")
    largest, smallest = float(w.max()), float(w.min())
    levels = smallest * 32767.0 / largest
    return {"max_abs_weight": largest, "min_abs_weight": smallest,
            "int32_headroom": (2**31 - 1) / largest,
            "int16_levels_of_smallest": levels,
            "int16_rel_error_of_smallest": 0.5 / levels if levels > 0 else float("inf")}
