"""What the robot is asked to do: a playback table (table mode) or a controller (on-chip CPG mode).

The plan is also what a run is compared against: in table mode the table replayed cyclically,
in CPG mode the controller's commands simulated on the host (`cpg.model.load_controller`).
Tick i of a run (run_tick i) is planned at row ``i % rows`` or controller tick i.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.errors import UserError

from .protocol import JOINTS, TICK_US

TICK_S = TICK_US * 1e-6


@dataclass
class Plan:
    mode: str  # "table" | "cpg"
    source: str
    angles_deg: np.ndarray  # (rows, 4): the table, or the simulated controller commands per tick
    cyclic: bool
    neuron_names: list[str] | None = None

    def table_cdeg(self) -> np.ndarray:
        cdeg = np.rint(self.angles_deg * 100.0)
        if np.any(np.abs(cdeg) > 32767):
            raise UserError(f"{self.source}: table angles must lie within +-327 deg")
        return cdeg.astype(np.int16)

    def planned_deg(self, run_ticks: np.ndarray) -> np.ndarray:
        """(N, 4) planned angles at these run ticks; NaN rows where the plan has no tick."""
        run_ticks = np.asarray(run_ticks, dtype=np.int64)
        out = np.full((len(run_ticks), len(JOINTS)), np.nan)
        rows = len(self.angles_deg)
        if self.cyclic:
            return self.angles_deg[run_ticks % rows]
        inside = (run_ticks >= 0) & (run_ticks < rows)
        out[inside] = self.angles_deg[run_ticks[inside]]
        return out


def load_table(path: str | Path) -> Plan:
    """A playback table CSV with one column per joint, ``<joint>_deg`` (e.g. results/human/playback_table.csv)."""
    path = Path(path)
    try:
        df = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise UserError(f"{path}: cannot read the playback table ({exc})") from None
    missing = [f"{j}_deg" for j in JOINTS if f"{j}_deg" not in df.columns]
    if missing:
        raise UserError(f"{path}: playback table lacks column(s) {', '.join(missing)}")
    angles = df[[f"{j}_deg" for j in JOINTS]].to_numpy(dtype=np.float64)
    if len(angles) == 0:
        raise UserError(f"{path}: playback table has no rows")
    if not np.all(np.isfinite(angles)):
        raise UserError(f"{path}: playback table has non-finite angles")
    return Plan("table", str(path), angles, cyclic=True)


def load_controller_plan(path: str | Path, duration_s: float) -> Plan:
    """The controller's commands for `duration_s`, simulated on the host (the reference backend)."""
    from cpg.model.controller import load_controller

    ctl = load_controller(path)
    missing = [j for j in JOINTS if j not in ctl.joint_names]
    if missing:
        raise UserError(f"{path}: the robot needs joint(s) {', '.join(missing)}; the controller has {', '.join(ctl.joint_names)}")
    if abs(ctl.servo_tick_s - TICK_S) > 1e-12:
        raise UserError(f"{path}: servo_tick_s {ctl.servo_tick_s!r} s; the robot ticks every {TICK_S} s")
    if ctl.network.n > 64:
        raise UserError(f"{path}: {ctl.network.n} neurons; a SAMPLE carries spike bits for at most 64")
    run = ctl.make_instance(backend="reference").run(int(np.ceil(duration_s / TICK_S)) + 50)
    commands = np.asarray(run.commands_deg, dtype=np.float64)[:, [ctl.joint_names.index(j) for j in JOINTS]]
    return Plan("cpg", str(path), commands, cyclic=False, neuron_names=list(ctl.network.names))


def load_plan(path: str | Path, mode: str, duration_s: float) -> Plan:
    if mode == "table":
        if str(path).endswith((".yaml", ".yml", ".json")):
            raise UserError(f"{path}: table mode replays a playback table CSV (e.g. results/human/playback_table.csv)")
        return load_table(path)
    if mode == "cpg":
        return load_controller_plan(path, duration_s)
    raise UserError(f"--mode must be table or cpg, got {mode!r}")
