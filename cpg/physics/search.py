"""Beyond the thesis: the contact simulation as the GA objective for the Canonical readout.

The thesis designed the readout (filter, scaling) by looking at joint angles. Here the
breeder GA (`cpg.search.ga`) tunes three readout genes of a Canonical gait for walking
speed in the contact simulation, at bounded slip and without servo saturation:

- ``hip_amplitude``: the hips' scaling range about its midpoint times this factor;
- ``knee_flexion``: the knees' flexion (180 - knee) times this factor;
- ``knee_lag``: 1 + the knee commands' extra delay in periods (a longer or shorter filter
  lag; 1 = the kinematic design), see `cpg.physics.gaits.reshape_readout`.

Fitness (minimised): -speed + penalty * (fell + not walking + relative saturation excess), with
speed in m/s, so a member that breaks a bound loses ``penalty`` m/s per unit of violation; "not
walking" is forward at less than the lower end of ``verdict.speed_fraction`` of the ideal
no-slip speed, so walking backwards does not win. The GA's first member is the kinematic design
(all genes 1), so the best is never worse than it in the search's own (shorter) runs; the result
re-runs both at the full duration through the driver for the comparison (with slip: those
designs' fitness adds the relative slip excess, as the search did before issue 24).

One generation is one batch (`cpg.physics.batch.BatchEvaluator`, issue 24 item 1): every
member's run in native code, stopped at its fall. The batch has no contact scan, so the GA's
objective uses what it measures: speed from the end of the settling tick to the end of the run
(or the fall), fall, and the % of joint-steps at full drive up to then (`objective_metrics`);
`driver_objective_metrics` computes the same numbers from `Simulator.run`, bit for bit (tests),
and ``evaluator="driver"`` runs the search that way (the benchmark's "before").
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from cpg.errors import UserError
from cpg.robot import Geometry, Servo
from cpg.search.ga import Problem, search_from_settings

from .evaluate import evaluate_commands
from .gaits import reshape_readout
from .metrics import ideal_speed
from .simulate import Commands, Simulator

GENES = ("hip_amplitude", "knee_flexion", "knee_lag")


def reshaped(base: Commands, frequency_hz: float, genes: np.ndarray) -> Commands:
    hip, knee, lag = (float(g) for g in genes)
    return reshape_readout(base, frequency_hz, hip_amplitude=hip, knee_flexion=knee, knee_shift_periods=lag - 1.0)


def fitness(metrics: Mapping[str, Any], search: Mapping[str, Any], min_speed_fraction: float = 0.0) -> float:
    """-speed + penalty * violation; a fall and not walking forward (below `min_speed_fraction` of the ideal) count 1 each;
    the relative slip excess only when the metrics have slip (a driver run; the GA's batch has none)."""
    slip = metrics.get("slip_per_m")
    slip_excess = 0.0 if slip is None else 1.0 if not np.isfinite(slip) else \
        max(0.0, slip - search["max_slip_per_m"]) / search["max_slip_per_m"]
    sat_excess = max(0.0, metrics["saturation_pct"] - search["max_saturation_pct"]) / max(search["max_saturation_pct"], 1.0)
    ideal = metrics["ideal_speed_m_s"]
    backwards = not (ideal > 0 and metrics["speed_m_s"] >= min_speed_fraction * ideal)
    violation = float(metrics["fell"]) + float(backwards) + slip_excess + sat_excess
    return float(-metrics["speed_m_s"] + search["penalty_m_s"] * violation)


def _metrics(x_settle: float, x_end: float, steps: int, settle_steps: int, saturation_pct: float, fell: bool,
             dt: float, ideal: float) -> dict[str, Any]:
    if steps <= settle_steps:  # fell while settling
        speed = 0.0
    else:
        speed = (x_end - x_settle) / ((steps - settle_steps) * dt)
    return {"speed_m_s": float(speed), "saturation_pct": float(saturation_pct), "fell": bool(fell), "ideal_speed_m_s": ideal}


def objective_metrics(result, sim: Simulator, settle_ticks: int, tick_s: float, ideals) -> list[dict[str, Any]]:
    """Per member of a `BatchResult` (run with record_ticks): speed from the end of tick `settle_ticks` - 1 to the end or
    the fall, saturation % of joint-steps until then, fell; `ideals` each member's no-slip speed of its commands."""
    dt = float(sim.model.opt.timestep)
    spt = int(round(tick_s / dt))
    L = sim.settings.pole_length_m
    out = []
    for i in range(len(result.distance_m)):
        steps = int(round(result.simulated_s[i] / dt))
        x_settle = float(L * result.tick_qpos[i, settle_ticks - 1, sim.yaw]) if steps >= settle_ticks * spt else float("nan")
        out.append(_metrics(x_settle, float(result.distance_m[i]), steps, settle_ticks * spt, result.saturation_pct[i],
                            bool(result.fell[i]), dt, float(ideals[i])))
    return out


def driver_objective_metrics(sim: Simulator, commands: Commands, settle_ticks: int, ideal: float, *,
                             fall_hip_height_m: float, fall_pitch_rad: float) -> dict[str, Any]:
    """`objective_metrics` of one member from `Simulator.run` (the same numbers: tests/test_physics_search.py)."""
    traj = sim.run(commands, fall_hip_height_m=fall_hip_height_m, fall_pitch_rad=fall_pitch_rad,
                   stop_after_fall_s=commands.tick_s)  # past the fall to the next whole tick: the fall's state is kept
    dt, spt = traj.dt_s, traj.steps_per_tick
    fell = traj.fell_at_s is not None
    steps = int(round((traj.fell_at_s - commands.t0_s) / dt)) if fell else len(commands.angles_deg) * spt
    L = sim.settings.pole_length_m
    x_settle = float(L * traj.qpos[settle_ticks * spt - 1, sim.yaw]) if steps >= settle_ticks * spt else float("nan")
    saturation = 100.0 * np.int64(traj.saturated[:steps].sum()) / max(1, steps * traj.saturated.shape[1])
    return _metrics(x_settle, float(L * traj.qpos[steps - 1, sim.yaw]), steps, settle_ticks * spt, saturation, fell, dt, ideal)


def search_readout(sim: Simulator, base: Commands, frequency_hz: float, geo: Geometry, servos: Mapping[str, Servo],
                   cfg: Mapping[str, Any], seed: int, *, evaluator: str = "batch", nthread: int = 1,
                   designs: bool = True) -> dict[str, Any]:
    """Run the GA (one generation per batch, or ``evaluator="driver"``: member by member through `Simulator.run`, the same
    numbers); returns the best genes, the history, the GA's evaluations per CPU second and both designs re-run at
    cfg['duration_s'] (`designs` False: none)."""
    import time

    from .batch import BatchEvaluator

    if evaluator not in ("batch", "driver"):
        raise UserError(f"physics search: evaluator must be batch or driver, got {evaluator!r}")
    search = cfg["search"]
    n_short = int(round(search["duration_s"] / base.tick_s))
    short = Commands(base.angles_deg[:n_short], base.tick_s, base.t0_s)
    evaluations: list[dict[str, Any]] = []
    min_speed = cfg["verdict"]["speed_fraction"][0]
    settle_ticks = max(1, int(np.ceil(cfg["settle_s"] / base.tick_s - 1e-9)))
    fall = {"fall_hip_height_m": cfg["fall_hip_height_m"], "fall_pitch_rad": float(np.radians(cfg["fall_pitch_deg"]))}
    batch = BatchEvaluator(sim, nthread=nthread) if evaluator == "batch" else None
    cpu = [0.0]

    def objective(population: np.ndarray) -> np.ndarray:
        start = time.process_time()
        members = [reshaped(short, frequency_hz, genes) for genes in population]
        ideals = [ideal_speed(c, geo, settle_ticks) for c in members]
        if batch is not None:
            result = batch.evaluate(np.stack([c.angles_deg for c in members]), tick_s=short.tick_s, t0_s=short.t0_s,
                                    record_ticks=True, **fall)
            rows = objective_metrics(result, sim, settle_ticks, short.tick_s, ideals)
        else:
            rows = [driver_objective_metrics(sim, c, settle_ticks, ideal, **fall) for c, ideal in zip(members, ideals)]
        out = np.array([fitness(m, search, min_speed) for m in rows])
        cpu[0] += time.process_time() - start
        for genes, m, value in zip(population, rows, out):
            evaluations.append({"genes": [float(g) for g in genes], "fitness": float(value), **m})
        return out

    bounds = search["bounds"]
    problem = Problem(objective, GENES, lower=np.array([bounds[g][0] for g in GENES]),
                      upper=np.array([bounds[g][1] for g in GENES]))
    ga = search_from_settings(search["ga"], -np.inf, int(search["max_generations"]), "physics.search.ga")
    try:
        result = ga.minimise(problem, np.ones(len(GENES)), seed)
    finally:
        if batch is not None:
            batch.close()
    compared = {}
    for name, genes in (("kinematic", np.ones(len(GENES))), ("physics_ga", result.best_genes)) if designs else ():
        run = evaluate_commands(sim, reshaped(base, frequency_hz, genes), frequency_hz, geo, servos, cfg)
        m = run.metrics
        compared[name] = {"genes": dict(zip(GENES, map(float, genes))), "fitness": fitness(m, search, min_speed),
                         "speed_m_s": m["speed_m_s"], "ideal_speed_m_s": m["ideal_speed_m_s"],
                         "slip_per_m": m["slip_per_m"], "saturation_pct": m["saturation_pct"], "fell": m["fell"],
                         "flight": m["support"]["flight"], "torque_fraction": m["torque_fraction"],
                         "walks": run.verdict["walks"]}
    return {"frequency_hz": frequency_hz, "seed": seed, "generations": result.generations,
            "evaluations": result.evaluations, "best_fitness_short": result.best_fitness, "evaluator": evaluator,
            "evaluations_per_cpu_s": len(evaluations) / cpu[0] if cpu[0] > 0 else float("nan"),
            "history": {k: v.tolist() for k, v in result.history.items()}, "designs": compared,
            "evaluated": evaluations}
