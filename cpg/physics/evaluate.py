"""One gait through both checks: the thesis' glued-foot torque analysis and the contact simulation.

`evaluate_commands` is what the pipeline rule, the friction sweep and the physics GA share,
so a gait is judged the same way everywhere. ``cfg`` is the config section ``physics``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from cpg.robot import JOINTS, Geometry, Servo, TorqueAnalysis, analyse_torques, servo_margins

from .metrics import gait_metrics, tick_means, verdict
from .model import PhysicsSettings
from .simulate import Commands, Simulator, Trajectory


@dataclass
class GaitRun:
    commands: Commands
    trajectory: Trajectory
    metrics: dict[str, Any]
    glued: TorqueAnalysis
    glued_margins: dict[str, dict[str, Any]]
    verdict: dict[str, Any]
    period_ticks: slice  # one steady period of the command ticks (for the GUI plots)


def settings_from_config(cfg: Mapping[str, Any], **override: Any) -> PhysicsSettings:
    base = PhysicsSettings.from_config({**cfg["model"], "supply_v": cfg["supply_v"]})
    return replace(base, **override) if override else base


def evaluate_commands(sim: Simulator, commands: Commands, frequency_hz: float, geo: Geometry,
                      servos: Mapping[str, Servo], cfg: Mapping[str, Any]) -> GaitRun:
    traj = sim.run(commands, fall_hip_height_m=cfg["fall_hip_height_m"])
    metrics = gait_metrics(traj, commands, geo, servos, settle_s=cfg["settle_s"], frequency_hz=frequency_hz)
    glued = analyse_torques({j: commands.joint(j) for j in JOINTS}, commands.tick_s, geo, t0_s=commands.t0_s)
    period = int(round(1.0 / frequency_hz / commands.tick_s))
    first = int(np.ceil(cfg["settle_s"] / commands.tick_s)) + 2  # past the settling and the 5-point stencil
    steady = slice(first, len(commands.angles_deg) - 2)
    margins = servo_margins(glued, servos, 1.0 / frequency_hz, steady)
    v = cfg["verdict"]
    judged = verdict(metrics, min_speed_fraction=v["min_speed_fraction_of_ideal"], max_slip_per_m=v["max_slip_per_m"],
                     max_saturation_pct=v["max_saturation_pct"])
    judged["glued_torque_margin"] = 1.0 - max(m["torque_fraction"] for m in margins.values())
    judged["glued_speed_margin"] = 1.0 - max(m["speed_fraction"] for m in margins.values())
    return GaitRun(commands, traj, metrics, glued, margins, judged, slice(first, first + period))


def sim_torque_per_tick(run: GaitRun) -> dict[str, np.ndarray]:
    """The contact simulation's servo torque, averaged over each command tick, per joint."""
    means = tick_means(run.trajectory.torque_nm, run.trajectory.steps_per_tick)
    return {j: means[:, k] for k, j in enumerate(JOINTS)}


def json_ready(value: Any) -> Any:
    """Plain JSON values: numpy scalars to Python, non-finite floats to None (JSON has no inf)."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return None if not np.isfinite(value) else float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def summary(run: GaitRun, gait: str, frequency_hz: float) -> dict[str, Any]:
    """The JSON a physics job writes (metrics, verdict, glued-foot margins): results only, so one config gives
    the same bytes every run (the job's time is its Snakemake benchmark file; simulation speed: bench_physics)."""
    return json_ready({"gait": gait, "frequency_hz": frequency_hz, "simulated_s": run.commands.duration_s,
                       "metrics": run.metrics, "verdict": run.verdict, "glued": run.glued_margins})


def gait_label(gait: str) -> str:
    """'canonical_1.5hz' -> 'Canonical 1.5 Hz', 'human_combined' -> 'human combined'."""
    m = re.fullmatch(r"canonical_([0-9.]+)hz", gait)
    return f"Canonical {m.group(1)} Hz" if m else gait.replace("_", " ")


def best_gait(summaries: list[Mapping[str, Any]]) -> dict[str, str]:
    """The fastest gait that walks with acceptable slip; else the fastest that walks; else the fastest."""
    def speed(s):
        return s["metrics"]["speed_m_s"]

    for why, keep in (("fastest gait that walks with slip within the bound", lambda s: s["verdict"]["walks"] and s["verdict"]["slip_ok"]),
                      ("fastest gait that walks (none keeps slip within the bound)", lambda s: s["verdict"]["walks"]),
                      ("fastest gait (none walks)", lambda s: True)):
        chosen = [s for s in summaries if keep(s)]
        if chosen:
            return {"gait": max(chosen, key=speed)["gait"], "why": why}
    raise ValueError("best_gait: no gaits")
