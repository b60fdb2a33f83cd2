"""One gait through both checks: the thesis' glued-foot torque analysis and the contact simulation.

`evaluate_commands` is what the pipeline rule, the friction sweep and the physics GA share,
so a gait is judged the same way everywhere. ``cfg`` is the config section ``physics``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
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
    """PhysicsSettings of the config section ``physics`` (its ``model`` mapping), with overrides (e.g. pitch)."""
    base = PhysicsSettings.from_config({**cfg["model"], "supply_v": cfg["supply_v"]})
    return replace(base, **override) if override else base


def run_duration_s(cfg: Mapping[str, Any], frequency_hz: float) -> float:
    """Settling plus the verdict's minimum number of strides, rounded up to a whole 20 ms tick (plus one)."""
    seconds = cfg["settle_s"] + cfg["verdict"]["min_strides"] / frequency_hz
    return 0.02 * (int(np.ceil(seconds / 0.02 - 1e-9)) + 1)


def evaluate_commands(sim: Simulator, commands: Commands, frequency_hz: float, geo: Geometry,
                      servos: Mapping[str, Servo], cfg: Mapping[str, Any]) -> GaitRun:
    """Simulate, measure, judge; a run that falls stops 1 s after the fall (nothing after it is measured)."""
    traj = sim.run(commands, fall_hip_height_m=cfg["fall_hip_height_m"], fall_pitch_rad=np.radians(cfg["fall_pitch_deg"]),
                   stop_after_fall_s=1.0)
    v = cfg["verdict"]
    metrics = gait_metrics(traj, commands, geo, servos, settle_s=cfg["settle_s"], frequency_hz=frequency_hz,
                           debounce_s=v["debounce_s"], swing_clearance_m=v["swing_clearance_m"])
    glued = analyse_torques({j: commands.joint(j) for j in JOINTS}, commands.tick_s, geo, t0_s=commands.t0_s)
    period = int(round(1.0 / frequency_hz / commands.tick_s))
    first = int(np.ceil(cfg["settle_s"] / commands.tick_s)) + 2  # past the settling and the 5-point stencil
    steady = slice(first, len(commands.angles_deg) - 2)
    margins = servo_margins(glued, servos, 1.0 / frequency_hz, steady)
    judged = verdict(metrics, v)
    judged["glued_torque_margin"] = 1.0 - max(m["torque_fraction"] for m in margins.values())
    judged["glued_speed_margin"] = 1.0 - max(m["speed_fraction"] for m in margins.values())
    return GaitRun(commands, traj, metrics, glued, margins, judged, slice(first, first + period))


def sim_torque_per_tick(run: GaitRun) -> dict[str, np.ndarray]:
    """The contact simulation's servo torque, averaged over each command tick, per joint (NaN after a fall's stop)."""
    means = tick_means(run.trajectory.torque_nm, run.trajectory.steps_per_tick)
    padded = np.full((len(run.commands.angles_deg), len(JOINTS)), np.nan)  # a run stopped after a fall is shorter
    padded[: len(means)] = means
    return {j: padded[:, k] for k, j in enumerate(JOINTS)}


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


def summary(run: GaitRun, gait: str, frequency_hz: float, pitch: str) -> dict[str, Any]:
    """The JSON a physics job writes (metrics, verdict, glued-foot margins): results only, so one config gives
    the same bytes every run (the job's time is its Snakemake benchmark file; simulation speed: bench_physics)."""
    simulated = float(run.trajectory.t_s[-1] - run.commands.t0_s)
    return json_ready({"gait": gait, "pitch": pitch, "frequency_hz": frequency_hz, "simulated_s": simulated,
                       "metrics": run.metrics, "verdict": run.verdict, "glued": run.glued_margins})


def gait_label(gait: str) -> str:
    """'canonical_1.5hz' -> 'Canonical 1.5 Hz', 'human_combined' -> 'human combined'."""
    m = re.fullmatch(r"canonical_([0-9.]+)hz", gait)
    return f"Canonical {m.group(1)} Hz" if m else gait.replace("_", " ")


def check_physics_config(cfg: Mapping[str, Any], gaits: Sequence[str] | None = None) -> None:
    """Cross-field checks of the config section ``physics`` through the settings objects, before any work.

    Builds the PhysicsSettings of every reading, of the dsPIC's PWM frame and of every sensitivity run
    (each assumed parameter at each factor), and checks the names the rules look up; raises UserError.
    """
    from .sensitivity import ASSUMED
    from .validation import miscaled

    for pitch in cfg["readings"]:
        base = settings_from_config(cfg, pitch=pitch)
    replace(base, pwm_period_s=cfg["validation"]["dspic"]["frame_s"])
    for name in ASSUMED:
        for factor in cfg["sensitivity"]["factors"]:
            try:
                replace(base, **{name: getattr(base, name) * factor})
            except UserError as exc:
                raise UserError(f"physics.sensitivity.factors: {factor!r} x {name} is not a valid model ({exc})") from None
    fault = cfg["validation"]["knee_fault"]
    miscaled(Commands(np.full((1, len(JOINTS)), 180.0), 0.02), fault["joint"], fault["commanded_deg"], fault["reached_deg"])
    if gaits is not None and cfg["sensitivity"]["gait"] not in gaits:
        raise UserError(f"physics.sensitivity.gait: {cfg['sensitivity']['gait']!r} is not one of the physics gaits "
                        f"({', '.join(gaits) or 'none'})")
    for key in ("push_after_s", "after_push_s", "push_duration_s"):
        if cfg["disturbance"][key] < 0:
            raise UserError(f"physics.disturbance.{key} must be >= 0, got {cfg['disturbance'][key]!r}")
