"""The physics GA (cpg.physics.search) on the batched evaluator: the same numbers as member-by-member `Simulator.run`.

Oracle: `driver_objective_metrics`, computed from the driver's trajectory (its states, fall time and saturated
steps), against `objective_metrics` of one batch; and the whole search with either evaluator (same history, best
genes and evaluations).
"""

from pathlib import Path

import numpy as np
import pytest

from cpg.physics import Commands, PhysicsSettings, Simulator
from cpg.physics.batch import BatchEvaluator
from cpg.physics.metrics import ideal_speed
from cpg.physics.search import driver_objective_metrics, fitness, objective_metrics, reshaped, search_readout
from cpg.robot import load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")


def stepping(seconds: float, f: float = 1.0) -> Commands:
    """Hips +-20 deg in antiphase, the swing knee bent to 140 deg; 20 ms ticks from t0 = 0.02 (phase 0 at tick 0)."""
    t = np.arange(int(round(seconds / 0.02))) * 0.02
    s = np.sin(2 * np.pi * f * t)
    return Commands(np.stack([20 * s, 180 - 40 * np.clip(s, 0, None), -20 * s, 180 - 40 * np.clip(-s, 0, None)], axis=1),
                    0.02, 0.02)


GENES = np.array([[1.0, 1.0, 1.0], [1.3, 0.6, 0.8], [0.5, 1.2, 1.25], [1.2, 0.3, 1.0]])


@pytest.mark.parametrize("pitch", ["locked", "free"])
def test_batch_objective_is_the_drivers(pitch):
    sim = Simulator(GEO, SERVOS, PhysicsSettings(pitch=pitch))
    base = stepping(2.0)
    members = [reshaped(base, 1.0, g) for g in GENES]
    ideals = [ideal_speed(c, GEO, 10) for c in members]
    with BatchEvaluator(sim) as ev:
        result = ev.evaluate(np.stack([c.angles_deg for c in members]), tick_s=0.02, t0_s=base.t0_s, record_ticks=True,
                             fall_hip_height_m=0.1, fall_pitch_rad=1.0)
    batch = objective_metrics(result, sim, 10, 0.02, ideals)
    driver = [driver_objective_metrics(sim, c, 10, ideal, fall_hip_height_m=0.1, fall_pitch_rad=1.0)
              for c, ideal in zip(members, ideals)]
    assert batch == driver  # bit for bit: speed, saturation, fall
    if pitch == "free":
        assert any(m["fell"] for m in driver)  # falls mid-run are covered
    else:
        assert not any(m["fell"] for m in driver) and any(m["speed_m_s"] != 0 for m in driver)


def test_fitness_without_slip_ignores_the_slip_bound():
    search = {"max_slip_per_m": 0.3, "max_saturation_pct": 5.0, "penalty_m_s": 1.0}
    walking = {"speed_m_s": 0.2, "saturation_pct": 0.0, "fell": False, "ideal_speed_m_s": 0.25}
    assert fitness(walking, search, 0.5) == pytest.approx(-0.2)
    assert fitness({**walking, "slip_per_m": 0.6}, search, 0.5) == pytest.approx(-0.2 + 1.0)  # (0.6 - 0.3) / 0.3
    assert fitness({**walking, "fell": True, "saturation_pct": 10.0}, search, 0.5) == pytest.approx(-0.2 + 1.0 + 1.0)


def test_search_on_the_batch_is_the_search_on_the_driver():
    cfg = {"settle_s": 0.2, "fall_hip_height_m": 0.1, "fall_pitch_deg": 57.0, "verdict": {"speed_fraction": [0.5, 1.2]},
           "search": {"duration_s": 1.5, "max_slip_per_m": 0.3, "max_saturation_pct": 5.0, "penalty_m_s": 1.0,
                      "max_generations": 2, "bounds": {"hip_amplitude": [0.5, 1.3], "knee_flexion": [0.3, 1.2],
                                                       "knee_lag": [0.75, 1.25]},
                      "ga": {"population": 4, "init_spread": 1.5, "truncation": 0.5, "sigma_initial": 0.1,
                             "sigma_min": 0.01, "sigma_max": 0.5}}}
    sim = Simulator(GEO, SERVOS, PhysicsSettings())
    base = stepping(1.5)
    runs = {evaluator: search_readout(sim, base, 1.0, GEO, SERVOS, cfg, 5, evaluator=evaluator, designs=False)
            for evaluator in ("batch", "driver")}
    a, b = runs["batch"], runs["driver"]
    assert a["evaluated"] == b["evaluated"] and a["evaluations"] == b["evaluations"] > 0
    np.testing.assert_equal(a["history"], b["history"])  # (NaN where a generation has no rate yet)
    assert a["designs"] == {} and a["evaluator"] == "batch" and b["evaluator"] == "driver"
