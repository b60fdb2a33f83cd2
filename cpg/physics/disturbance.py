"""Disturbance scenarios: a reusable set a controller is judged on (survival % and distance).

`scenario_set(cfg, frequency_hz)` turns the config section ``physics.disturbance`` into a
list of `Scenario`s; `run_scenarios` runs one gait's commands through each and returns one
row per scenario; `survival_table` summarises the rows per kind. The set:

- nominal: no disturbance (the reference distance);
- push: a horizontal impulse at the hip along the path (+ forward, - backward) of each
  magnitude in ``push_n_s``, at each of ``push_phases`` evenly spaced phases of the gait
  period, in a stride drawn from the seeded generator (so a controller cannot learn one stride).
  The default ``push_n_s`` is a ladder (doubling from 0.02 N s to a cap, both directions): a rung
  above one that felled every phase in the same direction is not simulated (it counts as a fall,
  ``simulated`` False); `push_ladder` summarises it per direction: the largest impulse survived
  at each phase, ``fell90`` (the smallest impulse that fells >= 90 % of the phases) and the same
  for ``lost_footing`` (fell, or no foot on the floor for a whole period after the push);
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
import time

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


def longest_airborne_s(contact: np.ndarray, dt_s: float, start: int = 0) -> float:
    """The longest stretch of steps from `start` with no foot on the floor (contact: (steps, feet) bool), in s."""
    air = ~np.asarray(contact[start:], dtype=bool).any(axis=1)
    if not air.any():
        return 0.0
    edges = np.diff(np.concatenate([[0], air.astype(np.int8), [0]]))
    return float((np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max() * dt_s)


def _above_a_total_fall(rows: Sequence[Mapping[str, Any]], sc: Scenario) -> bool:
    """A push above a rung of the same direction at which every phase fell (the ladder stops there)."""
    rungs: dict[float, list[bool]] = {}
    for r in rows:
        if r["kind"] == "push" and np.sign(r["value"]) == np.sign(sc.value) and abs(r["value"]) < abs(sc.value):
            rungs.setdefault(abs(r["value"]), []).append(bool(r["survived"]))
    return any(not any(group) for group in rungs.values())


def run_scenarios(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings, commands: Commands,
                  scenarios: Sequence[Scenario], *, settle_s: float, fall_hip_height_m: float, fall_pitch_rad: float,
                  period_s: float | None = None, batch_pushes: bool = False, progress=None,
                  on_run=None) -> list[dict[str, Any]]:
    """One row per scenario: survived (no fall by the end), fell_at_s, distance along the path after settling,
    airborne_s (the longest stretch with no foot on the floor after the push, else after settling) and, with the
    gait's `period_s`, lost_footing (fell, or airborne for at least a whole period: a stride without a landing).

    `batch_pushes`: each rung's pushes (every phase) run as one `cpg.physics.batch.BatchEvaluator` batch, a push per
    member (the servo law in native code, ~4x cheaper: 30 s vs 125 s of CPU for the 7 locked ladders):
    survived, fell_at_s and distance_m bit-identical to the driver's (tests), but no contacts, so airborne_s is
    None and lost_footing only says a fall (None when it stood); nor does ``on_run`` see them (`simulate` re-runs one).
    ``on_run(scenario, trajectory, row)`` sees every scenario that was simulated by the driver (not the pushes after
    a nominal fall, whose row is the nominal's, nor the ladder's rungs above a total fall): the recordings pick there.
    """
    base = Simulator(geo, servos, settings)
    rows: list[dict[str, Any]] = []
    nominal_fall = None
    evaluator, batched = None, {}
    for k, sc in enumerate(scenarios):
        sim = base if not sc.settings else Simulator(geo, servos, replace(settings, **sc.settings))
        reuse = (sc.kind == "push" and nominal_fall is not None and sc.disturbance.push_at_s >= nominal_fall)
        if reuse:
            row = {**rows[0], "name": sc.name, "kind": sc.kind, "value": sc.value, "phase": sc.phase, "pushed": False}
        elif sc.kind == "push" and _above_a_total_fall(rows, sc):
            row = {"name": sc.name, "kind": sc.kind, "value": sc.value, "phase": sc.phase, "survived": False,
                   "fell_at_s": None, "distance_m": None, "airborne_s": None, "pushed": False,
                   "simulated": False}
            if period_s is not None:
                row["lost_footing"] = True
        elif batch_pushes and sc.kind == "push" and _batch_rung(
                batched, evaluator := evaluator or _evaluator(base), commands,
                [s for s in scenarios if s.kind == "push" and s.value == sc.value
                 and not (nominal_fall is not None and s.disturbance.push_at_s >= nominal_fall)],
                sc, settle_s, fall_hip_height_m, fall_pitch_rad):
            row = dict(batched[sc.name])
            if period_s is not None:
                row["lost_footing"] = True if not row["survived"] else None
        else:
            traj = simulate(sim, commands, sc, fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad)
            end = len(traj.t_s) - 1
            start = min(int(np.searchsorted(traj.t_s, commands.t0_s + settle_s)), end)
            if traj.fell_at_s is not None:
                end = int(np.searchsorted(traj.t_s, traj.fell_at_s))
                end = min(max(end, start), len(traj.t_s) - 1)
            since = start if sc.kind != "push" else min(int(np.searchsorted(traj.t_s, sc.disturbance.push_at_s)), end)
            airborne = longest_airborne_s(traj.contact[: end + 1], traj.dt_s, since)
            row = {"name": sc.name, "kind": sc.kind, "value": sc.value, "phase": sc.phase,
                   "survived": traj.fell_at_s is None, "fell_at_s": traj.fell_at_s,
                   "distance_m": float(traj.hip_xz[end, 0] - traj.hip_xz[start, 0]), "airborne_s": airborne,
                   "pushed": sc.kind == "push"}
            if period_s is not None:
                row["lost_footing"] = bool(traj.fell_at_s is not None or airborne >= period_s - 1e-9)
            if sc.kind == "step":
                row["reached_step"] = bool(traj.hip_xz[:, 0].max() >= sc.settings["step_at_m"])
            if on_run is not None:
                on_run(sc, traj, row)
        if sc.kind == "nominal":
            nominal_fall = row["fell_at_s"]
        rows.append(row)
        if progress:
            progress(k + 1, len(scenarios), row)
    if evaluator is not None:
        evaluator.close()
    return rows


def disturbance_baseline(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings, commands: Commands,
                         cfg: Mapping[str, Any], frequency_hz: float, *, settle_s: float, fall_hip_height_m: float,
                         fall_pitch_rad: float, log=None) -> tuple[dict[str, Any], list[tuple[str, dict, Any]]]:
    """One gait's scenario set of ``physics.disturbance`` (`cfg`) in one reading: (rows, survival table, push ladder and
    the CPU seconds it took; [(name, row, trajectory)] of the recorded sample, a batched push re-run on the driver)."""
    short = Commands(commands.angles_deg[: int(round(scenario_duration_s(cfg, frequency_hz) / commands.tick_s))],
                     commands.tick_s, commands.t0_s)
    sim = Simulator(geo, servos, settings)
    scenarios = scenario_set(cfg, frequency_hz, commands.t0_s, robot_mass_kg(sim))
    fall = {"fall_hip_height_m": fall_hip_height_m, "fall_pitch_rad": fall_pitch_rad}

    def progress(k: int, n: int, row: Mapping[str, Any]) -> None:
        if log:
            distance = "-" if row["distance_m"] is None else f"{row['distance_m']:.3f}"
            log(f"scenario {k}/{n}: {row['name']}: survived {row['survived']}, {distance} m")

    simulated: dict[str, Any] = {}
    cpu = time.process_time()
    rows = run_scenarios(geo, servos, settings, short, scenarios, settle_s=settle_s, period_s=1.0 / frequency_hz,
                         batch_pushes=bool(cfg.get("batch_pushes", False)), progress=progress,
                         on_run=lambda sc, traj, row: simulated.__setitem__(sc.name, traj), **fall)
    cpu = time.process_time() - cpu
    if log:
        log(f"{len(rows)} scenarios in {cpu:.1f} s of CPU")
    recorded = []
    for name in recording_sample(rows, cfg["record"]):
        sc = next(sc for sc in scenarios if sc.name == name)
        traj = simulated.get(name) or simulate(sim if not sc.settings else Simulator(geo, servos, replace(settings, **sc.settings)),
                                               short, sc, **fall)
        recorded.append((name, next(r for r in rows if r["name"] == name), traj))
    return {"rows": rows, "table": survival_table(rows), "ladder": push_ladder(rows), "scenarios_cpu_s": cpu}, recorded


def simulate(sim: Simulator, commands: Commands, sc: Scenario, *, fall_hip_height_m: float, fall_pitch_rad: float):
    """One scenario's run by the driver (`sim` built with the scenario's settings), 0.2 s past a fall: a trajectory."""
    return sim.run(commands, fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad,
                   disturbance=sc.disturbance, stop_after_fall_s=0.2)


def _evaluator(sim: Simulator):
    from .batch import BatchEvaluator

    return BatchEvaluator(sim)


def _batch_rung(batched: dict, evaluator, commands: Commands, rung: Sequence[Scenario], sc: Scenario, settle_s: float,
                fall_hip_height_m: float, fall_pitch_rad: float) -> bool:
    """Fill `batched` (name -> row) with the rows of `sc`'s rung (its pushes at every phase) from one batch, a push per
    member, unless already there; False when the batch cannot give the driver's numbers (settling does not end a tick)."""
    if sc.name in batched:
        return True
    rows = _batch_pushes(evaluator, commands, rung, settle_s, fall_hip_height_m, fall_pitch_rad)
    if rows is None:
        return False
    batched.update({r["name"]: r for r in rows})
    return sc.name in batched


def _batch_pushes(evaluator, commands: Commands, pushes: Sequence[Scenario], settle_s: float, fall_hip_height_m: float,
                  fall_pitch_rad: float) -> list[dict[str, Any]] | None:
    """Push scenarios' rows from one batch (a push per member): the driver's survived, fell_at_s and distance (from the
    state at the end of the tick that ends the settling, at the fall or at the end); None when settling does not end a
    tick."""
    sim = evaluator.sim
    dt = float(sim.model.opt.timestep)
    spt = int(round(commands.tick_s / dt))
    n_steps = len(commands.angles_deg) * spt
    t_s = commands.t0_s + dt * np.arange(1, n_steps + 1)  # the driver's time axis
    start = min(int(np.searchsorted(t_s, commands.t0_s + settle_s)), n_steps - 1)
    if (start + 1) % spt or sim.yaw is None or not pushes:
        return None
    res = evaluator.evaluate(np.repeat(commands.angles_deg[None], len(pushes), axis=0), tick_s=commands.tick_s,
                             fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad, t0_s=commands.t0_s,
                             record_ticks=True, disturbance=[sc.disturbance for sc in pushes])
    L = sim.settings.pole_length_m
    rows = []
    for i, sc in enumerate(pushes):
        fell = bool(res.fell[i])
        fell_at = float(res.fell_at_s[i]) if fell else None
        end = min(max(int(np.searchsorted(t_s, fell_at)), start), n_steps - 1) if fell else n_steps - 1
        distance = 0.0 if end == start else float(L * res.final_qpos[i, sim.yaw] - L * res.tick_qpos[i, (start + 1) // spt - 1, sim.yaw])
        rows.append({"name": sc.name, "kind": sc.kind, "value": sc.value, "phase": sc.phase, "survived": not fell,
                     "fell_at_s": fell_at, "distance_m": distance, "airborne_s": None, "pushed": True, "simulated": True})
    return rows


def recording_sample(rows: Sequence[Mapping[str, Any]], which: str) -> list[str]:
    """Names of the scenarios to record: ``all``, ``none``, or ``sample``: the nominal run, the first disturbed
    scenario that falls and the ladder's fell90 push (forward, else backward; the first simulated phase at that
    impulse; no rung fells 90 %: the first push of the largest impulse), a recording costs more CPU than its run."""
    if which == "all":
        return [r["name"] for r in rows]
    if which == "none" or not rows:
        return []
    nominal = [r["name"] for r in rows if r["kind"] == "nominal"]
    disturbed = [r for r in rows if r["kind"] != "nominal" and not (r["kind"] == "push" and not r["pushed"])]
    fell = [r["name"] for r in disturbed if not r["survived"]]
    pushes = [r for r in disturbed if r["kind"] == "push"]
    pick = []
    for direction in push_ladder(rows):
        at = [r for r in pushes if np.sign(r["value"]) == direction["sign"] and abs(r["value"]) == direction["fell90_n_s"]]
        if at:
            pick = [at[0]["name"]]
            break
    if not pick and pushes:
        pick = [max(pushes, key=lambda r: abs(r["value"]))["name"]]
    return list(dict.fromkeys(nominal + fell[:1] + pick))


def push_ladder(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The push ladder per direction (forward first): per rung (|impulse|) the survival and footing % over the phases;
    the largest impulse survived at each phase (0: none), fell90_n_s (the smallest impulse felling >= 90 % of the
    phases; 0.0 when the nominal run falls before the push, None when no rung does) and lost_footing90_n_s (the same
    with a fall or a whole airborne period counted: rows from `run_scenarios` with ``period_s``)."""
    pushes = [r for r in rows if r["kind"] == "push"]
    nominal = next((r for r in rows if r["kind"] == "nominal"), None)
    nominal_fell = nominal is not None and nominal.get("fell_at_s") is not None and all(not r["pushed"] for r in pushes)
    out = []
    for sign, name in ((1.0, "forward"), (-1.0, "backward")):
        mine = [r for r in pushes if np.sign(r["value"]) == sign]
        if not mine:
            continue
        phases = sorted({r.get("phase") or 0.0 for r in mine})
        rungs = []
        for value in sorted({abs(r["value"]) for r in mine}):
            group = [r for r in mine if abs(r["value"]) == value]
            lost = [r.get("lost_footing", not r["survived"]) for r in group]
            known = [x for x in lost if x is not None]
            simulated = sum(bool(r.get("simulated", True)) and bool(r["pushed"]) for r in group)
            rungs.append({"impulse_n_s": value, "phases": len(group), "survival_pct": 100.0 * np.mean([r["survived"] for r in group]),
                          "footing_pct": 100.0 * (1.0 - np.mean(known)) if len(known) == len(lost) else None,
                          "simulated": simulated,
                          "mean_distance_m": float(np.mean(d)) if (d := [r["distance_m"] for r in group if r.get("distance_m") is not None]) else None})

        def first(key: str):
            if nominal_fell:
                return 0.0
            return next((g["impulse_n_s"] for g in rungs if g[key] is not None and g[key] <= 10.0 + 1e-9), None)

        survived = [max([abs(r["value"]) for r in mine if (r.get("phase") or 0.0) == ph and r["survived"]], default=0.0) for ph in phases]
        out.append({"direction": name, "sign": sign, "phases": phases, "rungs": rungs, "nominal_fell": nominal_fell,
                    "largest_survived_n_s": survived, "fell90_n_s": first("survival_pct"),
                    "lost_footing90_n_s": first("footing_pct"), "cap_n_s": rungs[-1]["impulse_n_s"],
                    "footing_measured": nominal_fell or all(g["footing_pct"] is not None for g in rungs)})
    return out


def recording_name(scenario_name: str) -> str:
    """A file name for a scenario's recording: 'push +0.1 N s at phase 0.125' -> 'push_+0.1_N_s_at_phase_0.125'."""
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", scenario_name).strip("_")


def survival_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per kind and value: scenarios, survival %, mean distance (m) of those simulated (None: none was)."""
    groups: dict[tuple[str, float], list] = {}
    for r in rows:
        groups.setdefault((r["kind"], r["value"]), []).append(r)
    return [{"kind": kind, "value": value, "scenarios": len(g), "survival_pct": 100.0 * np.mean([r["survived"] for r in g]),
             "mean_distance_m": float(np.mean(run)) if (run := [r["distance_m"] for r in g if r["distance_m"] is not None])
             else None} for (kind, value), g in groups.items()]


def overall_survival_pct(rows: Sequence[Mapping[str, Any]]) -> float:
    """Survival over the disturbed scenarios (the nominal excluded)."""
    disturbed = [r["survived"] for r in rows if r["kind"] != "nominal"]
    return 100.0 * float(np.mean(disturbed)) if disturbed else float("nan")
