"""Checks every written controller must pass, measured: precision, start-up, limits, reproduction.

- float32 against float64 (the precision a firmware would use): the same controller run
  for a fixed time in both, compared spike by spike and angle by angle (`cpg.firmware.compare`);
- start-up: commands clamped and the time a cold start spends outside the calibrated range,
  against the file's own (warm) start-up (`measure_startup`);
- limits: no command in a written table leaves its joint's limits;
- reproduction: the table is exactly what an instance of the file gives for as many ticks.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np

from cpg.firmware.compare import agreement
from cpg.model.controller import Controller
from cpg.protocols.controller_design import measure_startup
from cpg.sim.backends import make_instance


@dataclass(frozen=True)
class TableCheck:
    """One written command table (CSV columns tick, time_s, <joint>_deg) against its controller."""

    rows: int
    outside_limits: int  # commands beyond their joint's limits
    max_deviation_deg: float  # |table - instance run| over all rows and joints
    limits_deg: Mapping[str, tuple[float, float]]
    extremes_deg: Mapping[str, tuple[float, float]]


def check_table(ctl: Controller, table: Mapping[str, np.ndarray]) -> TableCheck:
    n = len(np.asarray(table["tick"]))
    run = make_instance(ctl, "numba").run(n)
    outside, deviation, extremes = 0, 0.0, {}
    for k, j in enumerate(ctl.joints):
        col = np.asarray(table[f"{j.name}_deg"], dtype=np.float64)
        outside += int(np.count_nonzero((col < j.limits_deg[0]) | (col > j.limits_deg[1])))
        deviation = max(deviation, float(np.max(np.abs(col - run.commands_deg[:, k]))))
        extremes[j.name] = (float(col.min()), float(col.max()))
    return TableCheck(n, outside, deviation, {j.name: j.limits_deg for j in ctl.joints}, extremes)


def precision(ctl: Controller, seconds: float) -> dict:
    """float32 against float64 over `seconds` from the file's start-up state (`Agreement` as a dict)."""
    n = max(1, int(round(seconds / ctl.servo_tick_s)))
    f64 = make_instance(ctl, "numba", "float64").run(n)
    f32 = make_instance(ctl, "numba", "float32").run(n)
    return agreement(f64.raster, f64.commands_deg, f32.raster, f32.commands_deg, ctl.servo_tick_s).to_dict()


def check_controller(ctl: Controller, tables: Mapping[str, Mapping[str, np.ndarray]], precision_s: float,
                     startup_s: float) -> dict:
    """Every check of one controller, as plain data for the report."""
    startup = measure_startup(ctl, max(1, int(round(startup_s / ctl.servo_tick_s))))
    return {
        "name": ctl.name, "neurons": ctl.network.n, "joints": ctl.joint_names, "startup_policy": ctl.startup,
        "precision_float32": precision(ctl, precision_s),
        "startup": asdict(startup),
        "tables": {name: asdict(check_table(ctl, table)) for name, table in tables.items()},
    }
