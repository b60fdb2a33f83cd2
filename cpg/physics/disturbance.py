"""Disturbance scenarios: a reusable set a controller is judged on (survival % and distance).

`scenario_set(cfg, frequency_hz)` turns the config section ``physics.disturbance`` into a
list of `Scenario`s; `run_scenarios` runs one gait's commands through each and returns one
row per scenario; `survival_table` summarises the rows per kind. The set:

- nominal: no disturbance (the reference distance);
- push: a horizontal impulse at the hip along the path (+ forward, - backward) of each
  magnitude in ``push_n_s``, at each of ``push_phases`` evenly spaced phases of the gait
  period, in a stride drawn from the seeded generator (so a controller cannot learn one stride);
- slope: the floor rising (+) or falling (-) by each of ``slopes_deg`` along the path;
- friction: each coefficient of ``frictions``;
- payload: each fraction of ``payload_fractions`` of the robot's own mass added at the hip axis;
- step: a step down of ``step_down_m`` at ``step_at_m`` of path ahead of the start.

Every scenario of a gait lasts `scenario_duration_s`. Everything is deterministic: the same config and seed give
the same scenarios and results.
A push scenario whose push comes after the nominal run's fall has the nominal's outcome (the
trajectory is the same up to the push), so it is not re-simulated.
"""

from __future__ import annotations

import re

from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.robot import Geometry, Servo

from .model import PhysicsSettings
from .simulate import Commands, Disturbance, Simulator


@dataclass(frozen=True)
class Scenario:
    name: str
    kind: str  # nominal | push | slope | friction | payload | step
    value: float  # the swept quantity (N s, deg, mu, fraction of the robot's mass, m)
    settings: Mapping[str, Any] = field(default_factory=dict)  # PhysicsSettings overrides
    disturbance: Disturbance | None = None
    phase: float | None = None  # pushes: the phase of the period


def scenario_duration_s(cfg: Mapping[str, Any], frequency_hz: float) -> float:
    """Every scenario of a gait lasts push_after_s + (push_strides + 1) periods + after_push_s (whole 20 ms ticks)."""
    seconds = cfg["push_after_s"] + (cfg["push_strides"] + 1) / frequency_hz + cfg["after_push_s"]
    return 0.02 * int(np.ceil(seconds / 0.02 - 1e-9))


def scenario_set(cfg: Mapping[str, Any], frequency_hz: float, t0_s: float, robot_mass_kg: float) -> list[Scenario]:
    """The scenarios of ``physics.disturbance`` for a gait of `frequency_hz` whose commands start at `t0_s`."""
    if not (np.isfinite(frequency_hz) and frequency_hz > 0):
        raise UserError(f"physics.disturbance: the gait frequency must be > 0 Hz, got {frequency_hz!r}")
    period = 1.0 / frequency_hz
    rng = np.random.default_rng(int(cfg["seed"]))
    first = float(cfg["push_after_s"])
    out = [Scenario("nominal", "nominal", 0.0)]
    n = int(cfg["push_phases"])
    for magnitude in cfg["push_n_s"]:
        for k in range(n):
            stride = int(rng.integers(0, int(cfg["push_strides"])))
            phase = k / n
            at = t0_s + first + (stride + phase) * period
            out.append(Scenario(f"push {magnitude:+g} N s at phase {phase:.3f}", "push", float(magnitude),
                                disturbance=Disturbance(push_n_s=float(magnitude), push_at_s=at,
                                                        push_duration_s=float(cfg["push_duration_s"])), phase=phase))
    for slope in cfg["slopes_deg"]:
        out.append(Scenario(f"slope {slope:+g} deg", "slope", float(slope), disturbance=Disturbance(slope_deg=float(slope))))
    for mu in cfg["frictions"]:
        out.append(Scenario(f"friction {mu:g}", "friction", float(mu), settings={"friction": float(mu)}))
    for fraction in cfg["payload_fractions"]:
        out.append(Scenario(f"payload +{100 * fraction:g} %", "payload", float(fraction),
                            settings={"payload_kg": float(fraction) * robot_mass_kg}))
    if cfg["step_down_m"] > 0:
        out.append(Scenario(f"step down {100 * cfg['step_down_m']:g} cm", "step", float(cfg["step_down_m"]),
                            settings={"step_down_m": float(cfg["step_down_m"]), "step_at_m": float(cfg["step_at_m"])}))
    return out


def robot_mass_kg(sim: Simulator) -> float:
    return float(sim.model.body_mass[sim.robot_bodies].sum())


def run_scenarios(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings, commands: Commands,
                  scenarios: Sequence[Scenario], *, settle_s: float, fall_hip_height_m: float, fall_pitch_rad: float,
                  progress=None, on_run=None) -> list[dict[str, Any]]:
    """One row per scenario: survived (no fall by the end), fell_at_s, distance along the path after settling.

    ``on_run(scenario, trajectory, row)`` sees every scenario that was simulated (not the pushes after a nominal
    fall, whose row is the nominal's): the recordings pick from there.
    """
    base = Simulator(geo, servos, settings)
    rows: list[dict[str, Any]] = []
    nominal_fall = None
    for k, sc in enumerate(scenarios):
        sim = base if not sc.settings else Simulator(geo, servos, replace(settings, **sc.settings))
        reuse = (sc.kind == "push" and nominal_fall is not None and sc.disturbance.push_at_s >= nominal_fall)
        if reuse:
            row = {**rows[0], "name": sc.name, "kind": sc.kind, "value": sc.value, "phase": sc.phase, "pushed": False}
        else:
            traj = sim.run(commands, fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad,
                           disturbance=sc.disturbance, stop_after_fall_s=0.2)
            end = len(traj.t_s) - 1
            start = min(int(np.searchsorted(traj.t_s, commands.t0_s + settle_s)), end)
            if traj.fell_at_s is not None:
                end = int(np.searchsorted(traj.t_s, traj.fell_at_s))
                end = min(max(end, start), len(traj.t_s) - 1)
            row = {"name": sc.name, "kind": sc.kind, "value": sc.value, "phase": sc.phase,
                   "survived": traj.fell_at_s is None, "fell_at_s": traj.fell_at_s,
                   "distance_m": float(traj.hip_xz[end, 0] - traj.hip_xz[start, 0]), "pushed": sc.kind == "push"}
            if sc.kind == "step":
                row["reached_step"] = bool(traj.hip_xz[:, 0].max() >= sc.settings["step_at_m"])
            if on_run is not None:
                on_run(sc, traj, row)
        if sc.kind == "nominal":
            nominal_fall = row["fell_at_s"]
        rows.append(row)
        if progress:
            progress(k + 1, len(scenarios), row)
    return rows


def recording_sample(rows: Sequence[Mapping[str, Any]], which: str) -> list[str]:
    """Names of the scenarios to record: ``all``, ``none``, or ``sample``: the nominal run and the first disturbed
    scenario that falls (none falls: the first push of the largest impulse), a recording costs more CPU than its run."""
    if which == "all":
        return [r["name"] for r in rows]
    if which == "none" or not rows:
        return []
    nominal = [r["name"] for r in rows if r["kind"] == "nominal"]
    disturbed = [r for r in rows if r["kind"] != "nominal" and not (r["kind"] == "push" and not r["pushed"])]
    fell = [r["name"] for r in disturbed if not r["survived"]]
    pushes = [r for r in disturbed if r["kind"] == "push"]
    strongest = [max(pushes, key=lambda r: abs(r["value"]))["name"]] if pushes else []
    return nominal + (fell[:1] or strongest)


def recording_name(scenario_name: str) -> str:
    """A file name for a scenario's recording: 'push +0.1 N s at phase 0.125' -> 'push_+0.1_N_s_at_phase_0.125'."""
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", scenario_name).strip("_")


def survival_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per kind and value: scenarios, survival %, mean distance (m)."""
    groups: dict[tuple[str, float], list] = {}
    for r in rows:
        groups.setdefault((r["kind"], r["value"]), []).append(r)
    return [{"kind": kind, "value": value, "scenarios": len(g), "survival_pct": 100.0 * np.mean([r["survived"] for r in g]),
             "mean_distance_m": float(np.mean([r["distance_m"] for r in g]))} for (kind, value), g in groups.items()]


def overall_survival_pct(rows: Sequence[Mapping[str, Any]]) -> float:
    """Survival over the disturbed scenarios (the nominal excluded)."""
    disturbed = [r["survived"] for r in rows if r["kind"] != "nominal"]
    return 100.0 * float(np.mean(disturbed)) if disturbed else float("nan")
