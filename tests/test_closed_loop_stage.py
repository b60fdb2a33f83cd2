"""The closed-loop stage (cpg.protocols.closed_loop, issue 22 items 2-5): genome <-> controller, the GA's scenario
sample, the fitness, config errors, and the PRC / drive measurements on constructed signals."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from cpg.errors import UserError
from cpg.model.controller import controller_from_dict, load_controller
from cpg.protocols import closed_loop as cl

ROOT = Path(__file__).resolve().parents[1]
HUMAN = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def human_genome():
    ctl = load_controller(HUMAN)
    raw = CONFIG["closed_loop"]["bases"]["human_combined"]
    return ctl, cl.genome_from_config(raw, ctl.network.names, "closed_loop.bases.human_combined", raw.get("drive"))


def test_genes_to_controller_and_back_through_the_file_format():
    ctl, genome = human_genome()
    rng = np.random.default_rng(3)
    genes = rng.uniform(cl.CODE_LOW, cl.CODE_HIGH, len(genome.terms))
    evolved = genome.controller(ctl, genes)
    data = evolved.to_dict()
    assert data["format_version"] == 2
    back = controller_from_dict(yaml.safe_load(yaml.safe_dump(data, sort_keys=False)), "round trip")
    assert back.to_dict() == data
    np.testing.assert_allclose(genome.genes_of(back), genes, rtol=0, atol=1e-12)
    # the currents are the affine code: centre 0, the ends +-bound
    bounds = np.array([t.bound for t in genome.terms])
    np.testing.assert_array_equal(genome.currents(genome.lower), -bounds)
    np.testing.assert_array_equal(genome.currents(genome.upper), bounds)
    assert np.all(genome.currents(genome.zero()) == 0.0)
    # every term landed where the config says: a pulse on the right input and neuron
    pulses = {s.name: dict(s.pulse.amplitude) for s in back.inputs.sensors if s.pulse is not None}
    for t, v in zip(genome.terms, genome.currents(genes)):
        if t.kind == "pulse":
            assert pulses[t.input][t.neuron] == pytest.approx(v, rel=1e-15)
    assert [s.name for s in back.inputs.sensors][-1] == "drive"  # the fixed (not evolved) drive input


def test_a_zero_feedback_controller_ticks_the_open_loop_commands_whatever_its_sensors_say():
    from cpg.sim.backends import make_instance

    ctl, genome = human_genome()
    zero = genome.controller(ctl, genome.zero())
    a, b = make_instance(ctl, backend="numba"), make_instance(zero, backend="numba")
    rng = np.random.default_rng(0)
    for _ in range(60):
        sample = {"left_foot": float(rng.integers(0, 2)), "right_foot": float(rng.integers(0, 2)),
                  "left_hip_angle": float(rng.normal(0, 20)), "right_hip_angle": float(rng.normal(0, 20)), "drive": 0.0}
        np.testing.assert_array_equal(a.tick().commands_deg, b.tick(sample).commands_deg)


class FakePlant(cl.Plant):
    """A plant that records which scenarios each batch ran and scores members by their inputs (no physics)."""

    def __init__(self):
        super().__init__(None, {}, None, 0.1, 1.0)
        self.calls, self.seeds, self.dists = [], [], []

    def robot_mass_kg(self):
        return 1.0

    def batch(self, controllers, scenario, ticks, *, sensor_seed=None, disturbances=None, sensor_seeds=None):
        self.calls.append((scenario.name, len(controllers), sensor_seed))
        self.seeds.append(sensor_seeds)
        self.dists.append(disturbances)
        gains = np.array([sum(abs(a) for s in (c.inputs.sensors if c.inputs else ()) if s.pulse
                              for _, a in s.pulse.amplitude) for c in controllers])
        n = len(controllers)

        class R:
            simulated_s = np.full(n, ticks * 0.02) * (1.0 - 0.5 * (scenario.kind == "slope"))
            distance_m = 1.0 + gains / 1e6
            fell = np.zeros(n, dtype=bool)
        return R()


def small_cfg(generations=3, population=4):
    c = CONFIG["closed_loop"]
    return {**c, "max_generations": generations, "ga": {**c["ga"], "population": population, "truncation": 0.5}}


def test_every_member_of_a_generation_sees_the_same_sample_and_each_generation_a_new_one_from_the_seed():
    ctl, genome = human_genome()
    cfg = small_cfg()
    runs = []
    for _ in range(2):
        plant = FakePlant()
        result = cl.evolve(plant, ctl, genome, 1.5, cfg, seed=5)
        runs.append((plant.calls, result))
    (calls, result), (calls2, result2) = runs
    assert calls == calls2 and np.array_equal(result["best_genes"], result2["best_genes"])  # deterministic
    gens = result["generations"]
    assert len(gens) == 3
    per_gen = [g["scenarios"].split("; ") for g in gens]
    for names in per_gen:  # nominal + `sample` distinct scenarios
        assert names[0] == "nominal" and len(set(names)) == len(names) == 1 + cfg["sample"]
    assert len({tuple(n) for n in per_gen}) > 1  # a new sample per generation
    # one batch per scenario, every member in it (population + the open loop for reference)
    expected = [(name, 4 + 1 if g == 0 else 3 + 1) for g, names in enumerate(per_gen) for name in names]
    assert [(n, k) for n, k, _ in calls[:len(expected)]] == expected
    # then the final choice: the zero genome, each generation's best and the GA's best on the whole set, one batch each
    final = calls[len(expected):]
    nominal, disturbed = cl.candidate_scenarios(plant, cfg["scenarios"], 1.5)
    assert [n for n, _, _ in final] == [s.name for s in [nominal] + disturbed] and {k for _, k, _ in final} == {1 + 3 + 1}
    sel = result["selection"]
    assert sel[0]["candidate"].startswith("zero") and sum(c["chosen"] for c in sel) == 1
    chosen = next(c for c in sel if c["chosen"])
    assert chosen["score"] == max(c["score"] for c in sel)  # the fake scores bigger pulses higher: never the zero genome here
    assert not np.array_equal(result["best_genes"], genome.zero())
    assert cl.generation_sample(list(range(20)), 3, 5, 2) == cl.generation_sample(list(range(20)), 3, 5, 2)
    # the score is survival x distance of the fake: member 0 of generation 1 is the zero genome = the open loop
    assert gens[0]["open_loop_score"] == pytest.approx(np.mean([1.0 if "slope" not in n else 0.5 for n in per_gen[0]]))


def test_score_is_mean_standing_fraction_times_mean_distance():
    alive = np.array([[1.0, 0.5], [0.5, 0.25]])
    dist = np.array([[2.0, -1.0], [1.0, -1.0]])
    np.testing.assert_allclose(cl.score(alive, dist), [0.75 * 1.5, 0.0])


@pytest.fixture(scope="module")
def plant():
    from cpg.physics.evaluate import settings_from_config
    from cpg.robot import load_geometry, load_servos

    ph = CONFIG["physics"]
    return cl.Plant(load_geometry(ROOT / ph["geometry"]), load_servos(ROOT / ph["servos"], ph["supply_v"]),
                    settings_from_config(ph, pitch="locked"), ph["fall_hip_height_m"], np.radians(ph["fall_pitch_deg"]))


def test_the_zero_feedback_genome_scores_as_the_open_loop_controller_and_the_fitness_is_deterministic(plant):
    ctl, genome = human_genome()
    nominal, disturbed = cl.candidate_scenarios(plant, CONFIG["closed_loop"]["scenarios"], 1.5)
    push = next(s for s in disturbed if s.kind == "push")
    feedback = genome.controller(ctl, np.where(np.arange(len(genome.terms)) < 2, 2.8, 2.0))
    members = [genome.controller(ctl, genome.zero()), ctl, feedback]
    first = cl.population_scores(plant, members, [nominal, push], ticks=75, sensor_seed=1)
    again = cl.population_scores(plant, members, [nominal, push], ticks=75, sensor_seed=1)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
        np.testing.assert_array_equal(first[key][..., 0], first[key][..., 1])  # zero feedback = open loop, bit for bit
    assert not np.array_equal(first["distance_m"][:, 2], first["distance_m"][:, 1])  # feedback changes the run


def test_config_errors_are_one_line_user_errors():
    ctl, _ = human_genome()
    raw = CONFIG["closed_loop"]["bases"]["human_combined"]
    where = "closed_loop.bases.human_combined"
    bad = [
        ({**raw, "terms": [{"input": "left_elbow", "kind": "gain", "neuron": "CPG1", "bound": 1.0}]}, "not a sensor"),
        ({**raw, "terms": [{"input": "left_foot", "kind": "gain", "neuron": "CPG9", "bound": 1.0}]}, "CPG9"),
        ({**raw, "terms": [{"input": "left_foot", "kind": "gain", "neuron": "CPG1", "bound": -1.0}]}, "bound"),
        ({**raw, "pulses": {}}, "pulses"),
        ({**raw, "terms": raw["terms"][:1] * 2}, "twice"),
    ]
    for section, word in bad:
        with pytest.raises(UserError) as e:
            cl.genome_from_config(section, ctl.network.names, where, raw.get("drive"))
        assert word in str(e.value) and "\n" not in str(e.value) and where in str(e.value)
    cfg = CONFIG["closed_loop"]
    for broken, word in [({**cfg, "bases": {"canonical_7hz": raw}}, "canonical_7hz"),
                         ({**cfg, "ga": {"populaton": 4}}, "populaton"),
                         ({**cfg, "sensors": {"adc_noise_counts": -1.0}}, "adc_noise_counts"),
                         ({**cfg, "robustness": {**cfg["robustness"], "bases": ["canonical_9hz"]}}, "robustness.bases")]:
        with pytest.raises(UserError) as e:
            cl.check_closed_loop_config(broken, ["human_combined", "canonical_1hz"])
        assert word in str(e.value) and "\n" not in str(e.value)


def test_the_schema_refuses_a_bad_closed_loop_section(tmp_path):
    from cpg.io.config import validate_schema

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    validate_schema(cfg)
    cfg["closed_loop"]["bases"]["human_combined"]["terms"][0]["kind"] = "spike"
    with pytest.raises(UserError) as e:
        validate_schema(cfg)
    assert "closed_loop" in str(e.value)


@pytest.mark.parametrize("section", ["scenarios", "robustness"])
def test_the_schema_refuses_a_record_key_the_stage_would_ignore(section):
    from cpg.io.config import validate_schema

    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    cfg["closed_loop"][section]["record"] = "all"
    with pytest.raises(UserError) as e:
        validate_schema(cfg)
    why = "the stage records none of these runs" if section == "scenarios" else "the stage records its video push runs only"
    assert str(e.value).endswith(f"closed_loop.{section}: key(s) 'record' not allowed here: {why}")
    assert "\n" not in str(e.value)


def test_phase_shift_and_crossings_on_a_sine():
    from cpg.physics.closed_loop import phase_shift, upward_crossings

    t = np.arange(0, 10, 0.02)
    f = 1.25
    ref = upward_crossings(t, np.sin(2 * np.pi * f * t))
    np.testing.assert_allclose(np.diff(ref), 1 / f, atol=1e-3)
    for shift in (0.1, -0.2, 0.3):  # a signal advanced by `shift` periods after t = 4 s
        x = np.where(t < 4, np.sin(2 * np.pi * f * t), np.sin(2 * np.pi * (f * t + shift)))
        got = phase_shift(ref, upward_crossings(t, x), 5.0, 1 / f)
        assert got == pytest.approx(shift, abs=0.01)


def test_strides_to_settle_counts_strides_until_two_in_a_row_are_near_the_target():
    ends = np.arange(1, 11, dtype=float)
    freq = np.array([1.0, 1.0, 1.3, 1.45, 1.6, 1.49, 1.52, 1.5, 1.5, 1.5])
    assert cl.strides_to_settle(ends, freq, 2.0, 10.0, 1.5, 0.05) == 4  # strides 3..: 1.3 1.45 1.6 1.49 1.52 -> 1.49 is the 4th
    assert cl.strides_to_settle(ends, freq, 0.0, 10.0, 3.0, 0.05) is None


def test_level_for_interpolates_the_monotone_stretch_around_zero_drive():
    m = [{"drive": d, "frequency_hz": f} for d, f in
         [(-140, 8.6), (-120, 2.3), (-100, 2.35), (-50, 1.65), (0, 1.45), (50, 0.95), (100, float("nan"))]]
    assert [d for d, _ in cl.monotone_stretch(m)] == [-100, -50, 0, 50]
    level, ok = cl.level_for(m, 1.2)
    assert ok and level == pytest.approx(25.0)
    assert cl.level_for(m, 0.5) == (50.0, False)


def test_the_evolved_controller_is_the_base_network_untouched():
    ctl, genome = human_genome()
    evolved = genome.controller(ctl, genome.upper)
    assert evolved.network == ctl.network and evolved.joints == ctl.joints and evolved.state == ctl.state
    assert replace(evolved, inputs=None, name=ctl.name) == ctl


def test_the_pitch_ablation_puts_the_torso_pitch_in_degrees_on_the_drive_input_and_nothing_else():
    from cpg.physics.closed_loop import INPUT_NAMES

    seen = []

    class Population:
        initial_deg, sensors = np.zeros((2, 4)), None

        def __call__(self, tick, observations):
            seen.append(observations)
            return np.zeros((2, 4))

    wrapped = cl.PitchSensor(Population())
    sensors = np.arange(2 * len(INPUT_NAMES), dtype=float).reshape(2, -1)
    sensors[:, INPUT_NAMES.index("drive")] = np.nan
    wrapped(3, {"sensors": sensors, "pitch_rad": np.array([0.1, -0.2]), "alive": np.ones(2, bool)})
    got = seen[0]["sensors"]
    k = INPUT_NAMES.index("drive")
    np.testing.assert_allclose(got[:, k], np.degrees([0.1, -0.2]))
    np.testing.assert_array_equal(np.delete(got, k, axis=1), np.delete(sensors, k, axis=1))
    assert np.isnan(sensors[:, k]).all()  # the evaluator's array is not changed in place
    ctl, _ = human_genome()
    raw = CONFIG["closed_loop"]["bases"]["human_combined"]
    g = cl.genome_from_config(raw, ctl.network.names, "x", raw.get("drive"), pitch_terms=raw["pitch_ablation"])
    assert sum(t.input == "drive" for t in g.terms) == len(raw["pitch_ablation"]) and not g.fixed
    with pytest.raises(UserError, match="not a sensor"):
        cl.genome_from_config({**raw, "terms": [{"input": "drive", "kind": "gain", "neuron": "CPG1", "bound": 1.0}]},
                              ctl.network.names, "x")


def test_robustness_runs_open_and_closed_loop_in_the_same_batch_and_summarises_by_hand_counted_cells():
    ctl, genome = human_genome()
    plant = FakePlant()
    cfg = {**CONFIG["closed_loop"]["robustness"], "trials": 3, "push_n_s": [1.0, -1.0], "push_phases": 2,
           "slopes_deg": [5.0], "frictions": [], "payload_fractions": [0.5], "step_down_m": 0.0}
    controllers = {"open loop": ctl, "closed loop": genome.controller(ctl, genome.upper)}
    rows = cl.robustness_rows(plant, controllers, cfg, 1.5, "locked")
    # one batch per scenario: every trial with both controllers, trial t's push and noise seed for both alike
    assert len(plant.calls) == 1 + 4 + 1 + 1 and all(k == 3 * 2 for _, k, _ in plant.calls)
    assert all(seeds == [cfg["seed"] + t for t in range(3) for _ in range(2)] for seeds in plant.seeds)
    for dists in plant.dists:
        assert dists[0::2] == dists[1::2]  # open and closed loop get the same disturbance in a trial
    cells = cl.robustness_cells(rows)
    assert all(c["trials"] == 3 for c in cells)
    # constructed cells: survival of a push cell and the largest push survived per phase, the payload carried walking
    made = [{"pitch": "free", "controller": "a", "kind": "nominal", "value": 0.0, "phase": None, "trials": 20,
             "survival_pct": 100.0, "mean_distance_m": 1.0}]
    for v, surv in ((0.5, 100.0), (1.0, 95.0), (2.0, 50.0), (-0.5, 85.0)):
        made.append({"pitch": "free", "controller": "a", "kind": "push", "value": v, "phase": 0.0, "trials": 20,
                     "survival_pct": surv, "mean_distance_m": 1.0})
    for v, surv, d in ((0.5, 100.0, 0.9), (1.0, 100.0, 0.4), (2.0, 50.0, 1.0)):
        made.append({"pitch": "free", "controller": "a", "kind": "payload", "value": v, "phase": None, "trials": 20,
                     "survival_pct": surv, "mean_distance_m": d})
    row = cl.robustness_summary(made, 90.0, 0.5)[0]
    assert row["push + phase 0.000: largest survived (N s)"] == 1.0
    assert row["push - phase 0.000: largest survived (N s)"] == 0.0
    assert row["largest payload carried walking (fraction of mass)"] == 0.5  # 1.0 survives but walks 0.4 of nominal
    felled = made + [{**c, "controller": "b", "survival_pct": 100.0 if c["value"] < 2.0 else 5.0} for c in made]
    felled = [{**c, "survival_pct": 8.0} if c["controller"] == "a" and c["kind"] == "push" and c["value"] == 2.0 else c
              for c in felled]
    target = cl.fell90_push(felled, "free", "a", "b")
    assert target["+"] == {"push_n_s": 2.0, "open_survival_pct": 8.0, "closed_survival_pct": 5.0} and target["-"] is None


def test_an_open_loop_controllers_phase_response_is_zero_at_every_phase(plant):
    """Its commands do not depend on the body, so a push moves no command crossing: a check of the measurement."""
    ctl = load_controller(HUMAN)
    cfg = {"phases": 2, "push_n_s": 0.5, "push_duration_s": 0.02, "push_after_s": 0.6, "measure_after_periods": 1,
           "measure_periods": 2}
    rows = cl.phase_response(plant, ctl, 1.5, cfg)
    assert [r["phase"] for r in rows] == [0.0, 0.5] and not any(r["fell"] for r in rows)
    assert all(r["phase_shift_periods"] == 0.0 for r in rows)
