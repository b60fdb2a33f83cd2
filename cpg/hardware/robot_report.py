"""The virtual RedBot's issue-23 runs in the hardware report: the closed loop on the chip, the re-tuning run and
the fault table, as (rows, caption) pairs for `cpg.reporting.html_table` (the numbers come from the runs' journals
and the plant's ground truth, plant.csv)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import pandas as pd

from . import protocol as p
from .retune import retune_pieces

#: the emulated chip behind each port
CHIPS = {"virtual": "host build", "qemu": "Cortex-M3 (QEMU)"}


def closed_loop_rows(run_dirs: Mapping[str, str | Path], controller: str) -> list[dict]:
    """A row per port (the chip it ran on): samples, expected, distance walked and the lowest hip (plant.csv), switch changes."""
    return [_closed_loop_row(port, Path(run), controller) for port, run in run_dirs.items()]


def _closed_loop_row(port: str, run: Path, controller: str) -> dict:
    s = pd.read_csv(run / "samples.csv")
    running = s[s.state == p.STATE_CPG]
    row = {"controller": controller, "chip": CHIPS.get(port, port), "samples": int(len(running)),
           "expected": int(running.run_tick.max() + 1) if len(running) else 0}
    if (run / "plant.csv").exists():
        plant = pd.read_csv(run / "plant.csv")
        row.update({"distance_m": float(plant.distance_m.iloc[-1] - plant.distance_m.iloc[0]),
                    "lowest_hip_m": float(plant.hip_height_m.min()),
                    "foot_switch_changes": int((running.switches.diff().fillna(0) != 0).sum())})
    return row


def parts(retune_dir: str | Path | None, faults_csv: str | Path | None, closed_loop_dirs: Mapping[str, str | Path] | None,
          closed_loop_controller: str = "") -> list[tuple[list[dict], str]]:
    """`closed_loop_dirs`: port (virtual, qemu) -> the closed-loop run's folder."""
    out = []
    if closed_loop_dirs:
        out.append((closed_loop_rows(closed_loop_dirs, closed_loop_controller),
                    "The closed-loop controller on the virtual RedBot (physics plant): its foot switches and potentiometers "
                    "read on the chip each tick and fed to the generated cpg_inputs()"))
    if retune_dir:
        out.append((retune_pieces(retune_dir), "On-line re-tuning over the link (LOAD_PARAMS at a period boundary): the left "
                                               "hip's period per parameter set, measured by its potentiometer and commanded"))
    if faults_csv:
        rows = pd.read_csv(faults_csv)[["fault", "detected", "detected_by", "latency_s", "max_deviation_deg", "steps_before",
                                        "end_state"]]
        rows["detected"] = rows["detected"].map({True: "yes", False: "no"})
        out.append((rows.to_dict("records"), "Faults a robot has: who detected each and after how long, how far the joints "
                                             "strayed from the fault-free run until then, the state the robot ended in"))
    return out
