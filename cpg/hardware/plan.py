"""What the robot is asked to do: a playback table (table mode) or a controller (on-chip CPG mode).

The plan is also what a run is compared against: in table mode the table replayed cyclically,
in CPG mode the controller's commands simulated on the host (`cpg.model.load_controller`).
Tick i of a run (run_tick i) is planned at row ``i % rows`` or controller tick i.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpg.errors import UserError
from cpg.sim.backends import make_instance

from .protocol import JOINTS, TICK_US

TICK_S = TICK_US * 1e-6
#: The joints' mechanical stops (thesis angles, deg): the hips swing +-90 deg about vertical (the
#: servo pulse range 600..2400 us), the knee flexes to 60 deg and cannot bend past straight (180).
#: The same stops as the physics model's (config `physics.model.hip_range_deg`, `knee_range_deg`).
#: The host refuses any command outside them before anything is sent to the robot.
MECHANICAL_RANGE_DEG = {"hip": (-90.0, 90.0), "knee": (60.0, 180.0)}


def joint_range_deg(joint: str) -> tuple[float, float]:
    """The mechanical stops of `joint` (``left_knee`` -> the knee's)."""
    return MECHANICAL_RANGE_DEG[joint.rsplit("_", 1)[-1]]


def check_mechanical_range(angles_deg: np.ndarray, source: str, what: str) -> None:
    """Refuse commands outside a joint's mechanical range, naming the first one (`what` names its row)."""
    for k, joint in enumerate(JOINTS):
        lo, hi = joint_range_deg(joint)
        bad = np.flatnonzero((angles_deg[:, k] < lo) | (angles_deg[:, k] > hi))
        if len(bad):
            i = int(bad[0])
            raise UserError(f"{source}: {what(i)}, {joint}: {angles_deg[i, k]:g} deg is outside the joint's mechanical "
                            f"range {lo:g} .. {hi:g} deg ({len(bad)} command(s) outside); nothing was sent to the robot")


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

    def write_csv(self, path: str | Path, n_ticks: int) -> None:
        """plan.csv: the planned angle of run ticks 0 .. n_ticks - 1 in the columns of `cpg angles`' angles.csv
        (`cpg.io.csv.command_columns`: tick, time_s = the end of the tick, <joint>_deg; nan past a controller's end)."""
        from cpg.io.csv import CsvWriter, command_column_names, command_columns

        ticks = np.arange(n_ticks)
        with CsvWriter(path, command_column_names(JOINTS), "plan CSV") as w:
            w.write_columns(command_columns(ticks, TICK_S, JOINTS, self.planned_deg(ticks)))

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
    from cpg.io.tables import read_table

    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: cannot read the playback table (no such file)")
    df = read_table(path, [f"{j}_deg" for j in JOINTS])  # the input layer: UTF-8, CSV, header, numbers
    angles = df[[f"{j}_deg" for j in JOINTS]].to_numpy(dtype=np.float64)
    if len(angles) == 0:
        raise UserError(f"{path}: playback table has no rows")
    if not np.all(np.isfinite(angles)):
        raise UserError(f"{path}: playback table has non-finite angles")
    check_mechanical_range(angles, str(path), lambda i: f"row {i + 2}")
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
    run = make_instance(ctl, backend="reference").run(int(np.ceil(duration_s / TICK_S)) + 50)
    commands = np.asarray(run.commands_deg, dtype=np.float64)[:, [ctl.joint_names.index(j) for j in JOINTS]]
    check_mechanical_range(commands, str(path), lambda i: f"tick {i} ({i * TICK_S:g} s)")
    return Plan("cpg", str(path), commands, cyclic=False, neuron_names=list(ctl.network.names))


def load_plan(path: str | Path, mode: str, duration_s: float) -> Plan:
    if mode == "table":
        if str(path).endswith((".yaml", ".yml", ".json")):
            raise UserError(f"{path}: table mode replays a playback table CSV (e.g. results/human/playback_table.csv)")
        return load_table(path)
    if mode == "cpg":
        return load_controller_plan(path, duration_s)
    raise UserError(f"--mode must be table or cpg, got {mode!r}")
