"""Fault runs on the virtual RedBot (issue 23 item 5): one run per fault of `cpg.hardware.faults`, on the
physics plant, with the host's FaultMonitor; a fault-free run of the same controller and seed first, the
baseline against which each fault's effect on the walk is measured (the plant's ground truth, plant.csv).

Per fault: who detected it and how (the host's monitor from the SAMPLEs; the brown-out: the chip's own
reset, seen by the host as BOOT), how long after its onset, how far the joints strayed from the fault-free
run between onset and detection, and the state the robot ended in (legs straightened by STOP, or not).
"""

from __future__ import annotations

import csv
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import protocol as p
from .faults import ROBOT_FAULTS, FaultMonitor, FaultyPlant, MonitorSettings, RobotFault

DETECTED_BY = {"stuck_switch": "host: the foot switch kept its state while the other foot stepped",
               "noisy_pot": "host: ADC jumps beyond the servo's slew",
               "disconnected_pot": "host: ADC at a rail, off the joint's range",
               "stalled_servo": "host: measured angle far from the command",
               "brownout": "chip: it rebooted (BOOT frame, tick counter restarted); host ends the run"}
#: legs straightened: every joint within this of the home pose (hips 0, knees 180) at the end of the run
SAFE_TOLERANCE_DEG = 5.0


@dataclass
class FaultResult:
    fault: str
    detected: bool
    detected_as: str
    detected_by: str
    latency_s: float  # from the fault's onset to the detection (nan: not detected)
    max_deviation_deg: float  # the joints (ground truth) vs the fault-free run, onset .. detection
    steps_before: int  # foot-switch closings (ground truth, force) between onset and detection
    end_state: str
    end_max_from_home_deg: float
    ended: str


def run_one(controller: Path, fault: RobotFault | None, duration_s: float, out: Path, *, target: str = "host",
            make_plant=None, monitor: MonitorSettings = MonitorSettings(), core_format: str = "fixed"):
    """One run with `fault` (None: fault-free) recorded in `out`; returns (outcome, the host clock when a
    brown-out was triggered or None)."""
    import time

    from .link import Link, open_port
    from .plan import load_controller_plan
    from .session import run_session
    from .virtual import VirtualRobot, make_physics_plant

    plant = (make_plant or make_physics_plant)()
    if fault is not None and fault.kind != "brownout":
        plant = FaultyPlant(plant, fault)
    out.mkdir(parents=True, exist_ok=True)
    with VirtualRobot(target, plant="physics", physics_plant=plant, controller=controller, core_format=core_format) as robot:
        fired = []

        def on_tick(t: float) -> None:
            if isinstance(plant, FaultyPlant):
                plant.arm(t)
            elif fault is not None and t >= fault.at_s and not fired:
                fired.append(time.monotonic())
                robot.reset()  # a brown-out: the chip reboots, the servos stay where they are

        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_controller_plan(controller, duration_s), duration_s, out, on_tick=on_tick,
                                  monitor=FaultMonitor(monitor), port_name=target)
        robot.plant_loop.close()
        robot.plant_loop.write_csv(out / "plant.csv")
    return outcome, (fired[0] if fired else None)


def _plant_ticks(out: Path) -> tuple[pd.DataFrame, int]:
    """plant.csv and the plant tick of run tick 0: its first running row (firmware_state); in a plant.csv without that
    column, from the firmware's tick counter (it counts plant ticks from its first line)."""
    plant = pd.read_csv(out / "plant.csv")
    if "firmware_state" in plant.columns and (plant.firmware_state > 0).any():
        return plant, int(np.argmax(plant.firmware_state.to_numpy() > 0))
    events = pd.read_csv(out / "events.csv")
    start = int(events[events.kind == "start"].tick.iloc[0])
    samples = pd.read_csv(out / "samples.csv")
    first = samples[samples.tick > start].iloc[0]
    offset = [o for o in range(-3, 4) if 0 <= int(first.tick) - o < len(plant)
              and all(plant[f"adc_{j}"].iloc[int(first.tick) - o] == first[f"adc_{j}"] for j in p.JOINTS)]
    return plant, (start + 1 - offset[0]) if offset else start + 1


def summarise(fault: RobotFault, out: Path, baseline: Path, outcome, reset_at: float | None = None) -> FaultResult:
    """`reset_at`: the host clock of a brown-out (its latency is the host's: BOOT received - reset, wall clock)."""
    events = pd.read_csv(out / "events.csv")
    start = int(events[events.kind == "start"].tick.iloc[0])
    found = events[events.kind == "fault"]
    plant, run0 = _plant_ticks(out)
    base, base0 = _plant_ticks(baseline)
    onset = int(round(fault.at_s / 0.02))
    joints = [f"{j}_deg" for j in p.JOINTS]
    if len(found):
        tick = int(found.tick.iloc[0]) - start - 1
        kind = found.detail.iloc[0].split(":", 1)[0]
    else:
        tick, kind = None, ""
    end = tick if tick is not None else len(plant) - run0
    a = plant[joints].to_numpy()[run0 + onset: run0 + end + 1]
    b = base[joints].to_numpy()[base0 + onset: base0 + end + 1]
    n = min(len(a), len(b))
    deviation = float(np.max(np.abs(a[:n] - b[:n]))) if n else float("nan")
    forces = plant[["left_foot_normal_N", "right_foot_normal_N"]].to_numpy()[run0 + onset: run0 + end + 1] > 0.1
    steps = int(np.sum(forces[1:] & ~forces[:-1])) if len(forces) > 1 else 0
    last = plant[joints].to_numpy()[-1]
    from_home = float(np.max(np.abs(last - np.asarray(p.HOME_DEG))))
    worst = p.JOINTS[int(np.argmax(np.abs(last - np.asarray(p.HOME_DEG))))]
    state = "legs straightened" if from_home <= SAFE_TOLERANCE_DEG else \
        f"stopped, not straight ({worst} {last[p.JOINTS.index(worst)]:.0f} deg)"
    latency = (tick - onset) * 0.02 if tick is not None else float("nan")
    if reset_at is not None and len(found):
        latency = float(found.host_time_s.iloc[0]) - reset_at
    return FaultResult(fault.kind, kind == fault.kind, kind, DETECTED_BY[fault.kind], latency, deviation, steps, state,
                       from_home, outcome.ended)


def fault_suite(controller: Path, faults: list[RobotFault], duration_s: float, out_dir: Path, *, target: str = "host",
                make_plant=None) -> list[FaultResult]:
    """The fault-free baseline, then every fault; writes faults.csv (the table of docs/hardware.md, "Faults")."""
    out_dir = Path(out_dir)
    baseline = out_dir / "none"
    run_one(controller, None, duration_s, baseline, target=target, make_plant=make_plant)
    results = []
    for fault in faults:
        outcome, reset_at = run_one(controller, fault, duration_s, out_dir / fault.kind, target=target, make_plant=make_plant)
        results.append(summarise(fault, out_dir / fault.kind, baseline, outcome, reset_at))
    with open(out_dir / "faults.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(asdict(results[0]).keys()) if results else ["fault"])
        w.writeheader()
        for r in results:
            w.writerow({k: (f"{v:.3f}" if isinstance(v, float) else v) for k, v in asdict(r).items()})
    return results


def default_faults(at_s: float, seed: int = 0) -> list[RobotFault]:
    """One of each: the left foot switch stuck closed, the left hip's potentiometer with 30 counts (8 deg) of
    noise, the left hip's potentiometer open (1023, the rail), the left knee's servo stalled, a brown-out."""
    levels = {"stuck_switch": 1.0, "noisy_pot": 30.0, "disconnected_pot": 1023.0, "stalled_servo": 1.0, "brownout": 0.0}
    joints = {"stalled_servo": "left_knee"}
    return [RobotFault(k, at_s=at_s, level=levels[k], joint=joints.get(k, "left_hip"), seed=seed) for k in ROBOT_FAULTS]
