"""The hardware stage's config check: what `cpg hw calibrate` refuses of the sweep (ordered ranges, a settling
shorter than a hold of a tick or more)."""

from __future__ import annotations

from typing import Any, Mapping

from cpg.protocols.config.checks import Checks

#: The shortest hold of a calibration sweep angle: one 20 ms servo tick.
MIN_HOLD_S = 0.02


def check(config: Mapping[str, Any], c: Checks) -> None:
    sweep = config["hardware"]["sweep"]
    for key in ("hip_deg", "knee_deg"):
        lo, hi = sweep[key]
        if not lo < hi:
            raise c.fail(["hardware", "sweep", key], f"[{lo!r}, {hi!r}]: the lower end must be below the upper")
    if sweep["hold_s"] < MIN_HOLD_S:
        raise c.fail(["hardware", "sweep", "hold_s"], f"{sweep['hold_s']!r} s is shorter than one 20 ms servo tick")
    if not sweep["settle_s"] < sweep["hold_s"]:
        raise c.fail(["hardware", "sweep", "settle_s"], f"{sweep['settle_s']!r} s is not shorter than each hold "
                     f"(hold_s = {sweep['hold_s']!r} s): no reading would count")
