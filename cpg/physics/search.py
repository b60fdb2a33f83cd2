"""Beyond the thesis: the contact simulation as the GA objective for the Canonical readout.

The thesis designed the readout (filter, scaling) by looking at joint angles. Here the
breeder GA (`cpg.search.ga`) tunes three readout genes of a Canonical gait for walking
speed in the contact simulation, at bounded slip and without servo saturation:

- ``hip_amplitude``: the hips' scaling range about its midpoint times this factor;
- ``knee_flexion``: the knees' flexion (180 - knee) times this factor;
- ``knee_lag``: 1 + the knee commands' extra delay in periods (a longer or shorter filter
  lag; 1 = the kinematic design), see `cpg.physics.gaits.reshape_readout`.

Fitness (minimised): -speed + penalty * (fell + not walking + relative slip excess +
relative saturation excess), with speed in m/s, so a member that breaks a bound loses
``penalty`` m/s per unit of violation; "not walking" is forward at less than the lower end of
``verdict.speed_fraction`` of the ideal no-slip speed, so walking backwards at low slip does not
win. The GA's first member is the kinematic design (all genes 1), so the best is never worse
than it in the search's own (shorter) runs; the result re-runs both at the full duration for
the comparison.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from cpg.robot import Geometry, Servo
from cpg.search.ga import Problem, search_from_settings

from .evaluate import evaluate_commands
from .gaits import reshape_readout
from .simulate import Commands, Simulator

GENES = ("hip_amplitude", "knee_flexion", "knee_lag")


def reshaped(base: Commands, frequency_hz: float, genes: np.ndarray) -> Commands:
    hip, knee, lag = (float(g) for g in genes)
    return reshape_readout(base, frequency_hz, hip_amplitude=hip, knee_flexion=knee, knee_shift_periods=lag - 1.0)


def fitness(metrics: Mapping[str, Any], search: Mapping[str, Any], min_speed_fraction: float = 0.0) -> float:
    """-speed + penalty * violation; a fall and not walking forward (below `min_speed_fraction` of the ideal) count 1 each."""
    slip = metrics["slip_per_m"]
    slip_excess = 1.0 if not np.isfinite(slip) else max(0.0, slip - search["max_slip_per_m"]) / search["max_slip_per_m"]
    sat_excess = max(0.0, metrics["saturation_pct"] - search["max_saturation_pct"]) / max(search["max_saturation_pct"], 1.0)
    ideal = metrics["ideal_speed_m_s"]
    backwards = not (ideal > 0 and metrics["speed_m_s"] >= min_speed_fraction * ideal)
    violation = float(metrics["fell"]) + float(backwards) + slip_excess + sat_excess
    return float(-metrics["speed_m_s"] + search["penalty_m_s"] * violation)


def search_readout(sim: Simulator, base: Commands, frequency_hz: float, geo: Geometry, servos: Mapping[str, Servo],
                   cfg: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Run the GA; returns the best genes, the history and both designs re-run at cfg['duration_s']."""
    search = cfg["search"]
    n_short = int(round(search["duration_s"] / base.tick_s))
    short = Commands(base.angles_deg[:n_short], base.tick_s, base.t0_s)
    evaluations: list[dict[str, Any]] = []
    min_speed = cfg["verdict"]["speed_fraction"][0]

    def objective(population: np.ndarray) -> np.ndarray:
        out = np.empty(len(population))
        for k, genes in enumerate(population):
            run = evaluate_commands(sim, reshaped(short, frequency_hz, genes), frequency_hz, geo, servos, cfg)
            out[k] = fitness(run.metrics, search, min_speed)
            evaluations.append({"genes": [float(g) for g in genes], "fitness": float(out[k]),
                                "speed_m_s": run.metrics["speed_m_s"], "slip_per_m": run.metrics["slip_per_m"],
                                "saturation_pct": run.metrics["saturation_pct"], "fell": run.metrics["fell"]})
        return out

    bounds = search["bounds"]
    problem = Problem(objective, GENES, lower=np.array([bounds[g][0] for g in GENES]),
                      upper=np.array([bounds[g][1] for g in GENES]))
    ga = search_from_settings(search["ga"], -np.inf, int(search["max_generations"]), "physics.search.ga")
    result = ga.minimise(problem, np.ones(len(GENES)), seed)
    designs = {}
    for name, genes in (("kinematic", np.ones(len(GENES))), ("physics_ga", result.best_genes)):
        run = evaluate_commands(sim, reshaped(base, frequency_hz, genes), frequency_hz, geo, servos, cfg)
        m = run.metrics
        designs[name] = {"genes": dict(zip(GENES, map(float, genes))), "fitness": fitness(m, search, min_speed),
                         "speed_m_s": m["speed_m_s"], "ideal_speed_m_s": m["ideal_speed_m_s"],
                         "slip_per_m": m["slip_per_m"], "saturation_pct": m["saturation_pct"], "fell": m["fell"],
                         "flight": m["support"]["flight"], "torque_fraction": m["torque_fraction"],
                         "walks": run.verdict["walks"]}
    return {"frequency_hz": frequency_hz, "seed": seed, "generations": result.generations,
            "evaluations": result.evaluations, "best_fitness_short": result.best_fitness,
            "history": {k: v.tolist() for k, v in result.history.items()}, "designs": designs,
            "evaluated": evaluations}
