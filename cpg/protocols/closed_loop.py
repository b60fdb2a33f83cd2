"""The closed-loop stage (issue 22 items 2-5): evolve a controller's sensor feedback in the contact simulation.

An evolved open-loop controller (the combined human controller, a Canonical gait) gets sensor inputs
(format version 2, docs/controller.md "Sensor inputs"): the foot switches, the joints' measured
angles and a tonic ``drive``, each entering named neurons as a gain on the level or as a current
pulse on an edge (phase reset). The project's breeder GA (`cpg.search.ga`, built through
`search_from_settings`) evolves the currents; each member is judged in the contact simulation
(`cpg.physics.batch`) on a seeded sample of the disturbance scenarios (`cpg.physics.disturbance`),
the same sample for every member of a generation and a new one each generation. Then the
robustness table (open loop against closed loop on the same scenarios and seeds), the
phase-response curve and the speed change through the drive input.

The genome. The breeder GA searches sign * exp(y) with the trial's sign fixed (a gene that is 0 in
the trial stays 0), so a signed current is coded as a positive code c in [CODE_LOW, CODE_HIGH]:
current = (c - CODE_CENTRE) * bound. The trial (every code at the centre) is the zero-feedback
controller, which runs the open loop's bits (zero gains and amplitudes add +0.0).

Fitness (minimised): -(mean over the sample of the fraction of the run the robot stood) x
max(0, mean distance walked in m), "survival x distance"; a member stops at its fall.
This module holds the logic; the files (controller YAML, CSV, figures, the report section) are the
workflow scripts'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.model.inputs import EDGES, Inputs, Pulse, SensorInput, input_names
from cpg.robot import JOINTS

CODE_LOW, CODE_CENTRE, CODE_HIGH = 1.0, 2.0, 3.0
KINDS = ("gain", "pulse")
#: a joint whose command swings less than this (deg, peak to peak) is not oscillating: no frequency
MIN_SWING_DEG = 1.0
#: a PRC or drive run goes on this long after a fall (as the disturbance scenarios), then stops
STOP_AFTER_FALL_S = 0.2


# --- the genome --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Term:
    """One evolved current: `input` enters `neuron` as a gain or a pulse amplitude within [-bound, bound]."""

    input: str
    kind: str  # gain | pulse
    neuron: str
    bound: float

    @property
    def name(self) -> str:
        return f"{self.input}->{self.neuron} ({self.kind})"


@dataclass(frozen=True)
class PulseShape:
    edge: str
    ticks: int
    threshold: float = 0.5


@dataclass(frozen=True)
class Genome:
    """Which inputs enter which neurons, and the genes <-> controller mapping."""

    terms: tuple[Term, ...]
    pulses: Mapping[str, PulseShape]
    delay_ticks: int = 1
    fixed: tuple[SensorInput, ...] = ()  # inputs added but not evolved (the drive)

    @property
    def gene_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.terms)

    @property
    def lower(self) -> np.ndarray:
        return np.full(len(self.terms), CODE_LOW)

    @property
    def upper(self) -> np.ndarray:
        return np.full(len(self.terms), CODE_HIGH)

    def zero(self) -> np.ndarray:
        """The zero-feedback genome (the GA's trial): every current 0."""
        return np.full(len(self.terms), CODE_CENTRE)

    def currents(self, genes: Sequence[float]) -> np.ndarray:
        g = np.asarray(genes, dtype=np.float64)
        if g.shape != (len(self.terms),):
            raise UserError(f"closed loop: a genome has {len(self.terms)} genes, got {g.shape}")
        return (g - CODE_CENTRE) * np.array([t.bound for t in self.terms])

    def genes(self, currents: Sequence[float]) -> np.ndarray:
        """The inverse of `currents`."""
        return CODE_CENTRE + np.asarray(currents, dtype=np.float64) / np.array([t.bound for t in self.terms])

    def inputs(self, genes: Sequence[float]) -> Inputs:
        values = self.currents(genes)
        order: list[str] = []
        gains: dict[str, dict[str, float]] = {}
        amps: dict[str, dict[str, float]] = {}
        for t, v in zip(self.terms, values):
            if t.input not in order:
                order.append(t.input)
            (gains if t.kind == "gain" else amps).setdefault(t.input, {})[t.neuron] = float(v)
        sensors = []
        for name in order:
            pulse = None
            if name in amps:
                p = self.pulses[name]
                pulse = Pulse(p.edge, float(p.threshold), int(p.ticks), tuple(amps[name].items()))
            sensors.append(SensorInput(name, tuple(gains.get(name, {}).items()), pulse))
        return Inputs(tuple(sensors) + tuple(self.fixed), int(self.delay_ticks))

    def controller(self, base, genes: Sequence[float], name: str | None = None):
        """The base controller with these sensor inputs (a format-2 controller; its network untouched)."""
        return replace(base, inputs=self.inputs(genes), name=name or f"{base.name}_closed_loop")

    def genes_of(self, ctl) -> np.ndarray:
        """A controller's evolved currents back as genes (the round trip of `controller`)."""
        if ctl.inputs is None:
            raise UserError(f"closed loop: controller {ctl.name!r} has no sensor inputs")
        found: dict[tuple[str, str, str], float] = {}
        for s in ctl.inputs.sensors:
            for n, g in s.gain:
                found[(s.name, "gain", n)] = g
            if s.pulse is not None:
                for n, a in s.pulse.amplitude:
                    found[(s.name, "pulse", n)] = a
        missing = [t.name for t in self.terms if (t.input, t.kind, t.neuron) not in found]
        if missing:
            raise UserError(f"closed loop: controller {ctl.name!r} lacks the genome's term(s) {', '.join(missing)}")
        return self.genes([found[(t.input, t.kind, t.neuron)] for t in self.terms])

    def describe(self, genes: Sequence[float]) -> list[dict[str, Any]]:
        """One row per evolved term: what enters where, its current and its share of the bound."""
        return [{"input": t.input, "kind": t.kind, "neuron": t.neuron, "current": float(v), "bound": t.bound,
                 "fraction_of_bound": float(v / t.bound)} for t, v in zip(self.terms, self.currents(genes))]


def genome_from_config(raw: Mapping[str, Any], neurons: Sequence[str], where: str, drive: Mapping[str, Any] | None = None,
                       source: str = "the controller", pitch_terms: Sequence[Mapping[str, Any]] = ()) -> Genome:
    """A base's genome section (``closed_loop.bases.<base>``) checked against its controller's neurons.

    `pitch_terms` (the ablation, `PitchSensor`): gains {neuron, bound} of the torso pitch, heard on the ``drive`` input."""
    vocabulary = input_names(JOINTS)
    terms, seen = [], set()
    rows = list(raw["terms"]) + [{"input": "drive", "kind": "gain", "neuron": t.get("neuron"), "bound": t.get("bound"),
                                  "pitch": True} for t in pitch_terms]
    if pitch_terms:
        drive = None  # the drive input carries the pitch
    for k, row in enumerate(rows):
        at = f"{where}.terms[{k}]"
        name, kind, neuron, bound = row.get("input"), row.get("kind"), row.get("neuron"), row.get("bound")
        if name not in vocabulary or (name == "drive" and not row.get("pitch")):
            raise UserError(f"{at}: input {name!r} is not a sensor; sensors are {', '.join(v for v in vocabulary if v != 'drive')}")
        if kind not in KINDS:
            raise UserError(f"{at}: kind must be one of {', '.join(KINDS)}, got {kind!r}")
        if neuron not in neurons:
            raise UserError(f"{at}: neuron {neuron!r} is not in {source}'s network ({', '.join(neurons)})")
        if isinstance(bound, bool) or not isinstance(bound, (int, float)) or not (math.isfinite(bound) and bound > 0):
            raise UserError(f"{at}: bound must be a positive finite current, got {bound!r}")
        if (name, kind, neuron) in seen:
            raise UserError(f"{at}: {name} -> {neuron} ({kind}) is given twice")
        seen.add((name, kind, neuron))
        terms.append(Term(str(name), str(kind), str(neuron), float(bound)))
    pulses = {}
    for name, p in (raw.get("pulses") or {}).items():
        if p.get("edge") not in EDGES:
            raise UserError(f"{where}.pulses.{name}: edge must be one of {', '.join(EDGES)}, got {p.get('edge')!r}")
        pulses[str(name)] = PulseShape(p["edge"], int(p["ticks"]), float(p.get("threshold", 0.5)))
    for t in terms:
        if t.kind == "pulse" and t.input not in pulses:
            raise UserError(f"{where}: input {t.input!r} has pulse terms but no entry in {where}.pulses (edge, ticks)")
    fixed = ()
    if drive:
        bad = [n for n in drive["neurons"] if n not in neurons]
        if bad:
            raise UserError(f"{where}.drive.neurons: {', '.join(map(repr, bad))} not in {source}'s network")
        fixed = (SensorInput("drive", tuple((str(n), 1.0) for n in drive["neurons"])),)
    return Genome(tuple(terms), pulses, int(raw.get("delay_ticks", 1)), fixed)


# --- the plant: simulators per scenario, the batch ----------------------------------------------------------------

@dataclass
class Plant:
    """The contact simulation a stage judges on: one `Simulator` per distinct settings override (cached)."""

    geo: Any
    servos: Mapping[str, Any]
    settings: Any  # PhysicsSettings (its pitch reading included)
    fall_hip_height_m: float
    fall_pitch_rad: float
    sensors: Any = None  # cpg.physics.sensors.SensorSettings (None: its defaults)
    nthread: int = 1
    tick_s: float = 0.02
    pitch_sensor: bool = False  # the ablation (NOT ON THE REDBOT): the torso pitch in deg heard on the 'drive' input
    render_size: tuple[int, int] | None = None  # offscreen frame size for videos (no effect on the physics)

    def __post_init__(self):
        self._sims: dict = {}

    def simulator(self, overrides: Mapping[str, Any] | None = None):
        from cpg.physics import Simulator

        key = tuple(sorted((overrides or {}).items()))
        if key not in self._sims:
            extra = {"render_size": tuple(self.render_size)} if self.render_size else {}
            self._sims[key] = Simulator(self.geo, self.servos, replace(self.settings, **dict(key)), **extra)
        return self._sims[key]

    def robot_mass_kg(self) -> float:
        from cpg.physics.disturbance import robot_mass_kg

        return robot_mass_kg(self.simulator())

    def sensor_settings(self, seed: int | None = None):
        from cpg.physics.sensors import SensorSettings

        s = self.sensors if self.sensors is not None else SensorSettings()
        return s if seed is None else replace(s, seed=int(seed))

    def batch(self, controllers: Sequence[Any], scenario, ticks: int, *, sensor_seed: int | None = None,
              disturbances: Sequence[Any] | None = None, sensor_seeds: Sequence[int] | None = None):
        """Every controller as a member of one batch run through `scenario` (its settings and disturbance); or, given,
        one disturbance per member (`disturbances`: pushes of their own, the scenario's settings) and one ADC noise
        seed per member (`sensor_seeds`)."""
        from cpg.physics.batch import BatchEvaluator, ControllerPopulation

        sim = self.simulator(scenario.settings if scenario is not None else None)
        sensors = ([self.sensor_settings(k) for k in sensor_seeds] if sensor_seeds is not None
                   else self.sensor_settings(sensor_seed))
        pop = ControllerPopulation(list(controllers), sensors=sensors)
        if self.pitch_sensor:
            pop = PitchSensor(pop)
        dist = list(disturbances) if disturbances is not None else (scenario.disturbance if scenario is not None else None)
        with BatchEvaluator(sim, nthread=self.nthread) as ev:
            return ev.evaluate(controller=pop, initial_deg=pop.initial_deg, ticks=int(ticks), tick_s=self.tick_s,
                               t0_s=self.tick_s, disturbance=dist,
                               fall_hip_height_m=self.fall_hip_height_m, fall_pitch_rad=self.fall_pitch_rad)


class PitchSensor:
    """The ablation, NOT ON THE REDBOT: a population whose members hear the torso's pitch about the pole (degrees, the
    model's true value, no noise) on their ``drive`` input, as a body-pitch sensor (an inclinometer or a pot on the
    pole's pitch hinge) would give it. The RedBot has no such sensor; this asks whether one would make pitch-free
    walking possible."""

    def __init__(self, population):
        from cpg.physics.closed_loop import INPUT_NAMES

        self.population, self.column = population, INPUT_NAMES.index("drive")
        self.initial_deg, self.sensors, self.reads_sensors = population.initial_deg, population.sensors, True

    def __call__(self, tick: int, observations: dict):
        levels = np.array(observations["sensors"], dtype=np.float64, copy=True)
        levels[:, self.column] = np.degrees(observations["pitch_rad"])
        return self.population(tick, {**observations, "sensors": levels})


def scenario_ticks(cfg: Mapping[str, Any], frequency_hz: float, tick_s: float = 0.02) -> int:
    from cpg.physics.disturbance import scenario_duration_s

    return int(round(scenario_duration_s(cfg, frequency_hz) / tick_s))


def candidate_scenarios(plant: Plant, cfg: Mapping[str, Any], frequency_hz: float):
    """The stage's scenario set (``closed_loop.scenarios``, the layout of ``physics.disturbance``): (nominal, disturbed)."""
    from cpg.physics.disturbance import scenario_set

    scenarios = scenario_set(cfg, frequency_hz, plant.tick_s, plant.robot_mass_kg())
    return scenarios[0], scenarios[1:]


def generation_sample(disturbed: Sequence[Any], size: int, seed: int, generation: int) -> list[Any]:
    """The scenarios of one generation: `size` of `disturbed` without replacement, from (seed, generation)."""
    if not disturbed or size <= 0:
        return []
    rng = np.random.default_rng([int(seed), int(generation)])
    k = min(int(size), len(disturbed))
    return [disturbed[i] for i in sorted(rng.choice(len(disturbed), size=k, replace=False))]


def score(alive_fraction: np.ndarray, distance_m: np.ndarray) -> np.ndarray:
    """Survival x distance per member from (scenarios, members) arrays: mean standing fraction x max(0, mean distance)."""
    return np.mean(alive_fraction, axis=0) * np.maximum(0.0, np.mean(distance_m, axis=0))


def population_scores(plant: Plant, controllers: Sequence[Any], scenarios: Sequence[Any], ticks: int,
                      sensor_seed: int = 0) -> dict[str, np.ndarray]:
    """Each member on each scenario (one batch per scenario): standing fraction, distance, fell; and the score."""
    alive = np.empty((len(scenarios), len(controllers)))
    distance = np.empty_like(alive)
    for k, sc in enumerate(scenarios):
        r = plant.batch(controllers, sc, ticks, sensor_seed=sensor_seed)
        alive[k] = r.simulated_s / (ticks * plant.tick_s)
        distance[k] = r.distance_m
    return {"alive_fraction": alive, "distance_m": distance, "score": score(alive, distance)}


def evolve(plant: Plant, base, genome: Genome, frequency_hz: float, cfg: Mapping[str, Any], seed: int,
           progress: Callable[[dict], None] | None = None) -> dict[str, Any]:
    """The breeder GA over the genome; fitness = -score on each generation's scenario sample (plus the nominal run);
    then the generations' best members, the GA's best and the zero genome judged on the whole set, the best chosen."""
    from cpg.search.ga import Problem, search_from_settings

    nominal, disturbed = candidate_scenarios(plant, cfg["scenarios"], frequency_hz)
    ticks = scenario_ticks(cfg["scenarios"], frequency_hz, plant.tick_s)
    generations: list[dict[str, Any]] = []

    def objective(population: np.ndarray) -> np.ndarray:
        g = len(generations) + 1
        sample = [nominal] + generation_sample(disturbed, cfg["sample"], seed, g)
        controllers = [genome.controller(base, genes) for genes in population] + [base]  # the open loop, same sample
        s = population_scores(plant, controllers, sample, ticks, sensor_seed=seed + g)
        scores = s["score"][:-1]
        best = int(np.argmax(scores))
        row = {"generation": g, "scenarios": "; ".join(sc.name for sc in sample), "best_score": float(scores[best]),
               "median_score": float(np.median(scores)), "open_loop_score": float(s["score"][-1]),
               "best_standing_fraction": float(s["alive_fraction"][:, best].mean()),
               "open_loop_standing_fraction": float(s["alive_fraction"][:, -1].mean()),
               "best_distance_m": float(s["distance_m"][:, best].mean()),
               "open_loop_distance_m": float(s["distance_m"][:, -1].mean())}
        generations.append(row)
        bests.append(np.array(population[best], dtype=np.float64))
        if progress:
            progress(row)
        return -scores

    bests: list[np.ndarray] = []
    problem = Problem(objective, genome.gene_names, lower=genome.lower, upper=genome.upper)
    search = search_from_settings(cfg["ga"], -np.inf, int(cfg["max_generations"]), "closed_loop.ga")
    result = search.minimise(problem, genome.zero(), seed)
    # the final choice: the GA keeps its elite with the score of the sample it was bred on, so every generation's best
    # member, the GA's best and the zero genome (the open loop; first, so it wins a tie) are judged again on the
    # whole scenario set, with the same seeds, and the best of them is the evolved controller
    labels = ["zero feedback (open loop)"] + [f"generation {g + 1} best" for g in range(len(bests))] + ["GA best"]
    candidates = [genome.zero()] + bests + [np.asarray(result.best_genes, dtype=np.float64)]
    final = population_scores(plant, [genome.controller(base, c) for c in candidates], [nominal] + list(disturbed), ticks,
                              sensor_seed=seed)
    chosen = int(np.argmax(final["score"]))
    selection = [{"candidate": lab, "score": float(final["score"][k]), "standing_fraction": float(final["alive_fraction"][:, k].mean()),
                  "distance_m": float(final["distance_m"][:, k].mean()), "chosen": k == chosen}
                 for k, lab in enumerate(labels)]
    genes = candidates[chosen]
    return {"best_genes": genes, "best_fitness": result.best_fitness, "generations": generations, "selection": selection,
            "scenarios": len(disturbed) + 1, "history": result.history, "evaluations": result.evaluations,
            "terms": genome.describe(genes)}


# --- the robustness table -------------------------------------------------------------------------------------------

def robustness_scenarios(plant: Plant, cfg: Mapping[str, Any], frequency_hz: float, trial: int):
    """Trial `trial`'s scenarios: the set of ``cfg`` with the push strides drawn from (seed, trial)."""
    from cpg.physics.disturbance import scenario_set

    return scenario_set({**cfg, "seed": int(cfg["seed"]) * 1000 + int(trial)}, frequency_hz, plant.tick_s,
                        plant.robot_mass_kg())


def robustness_rows(plant: Plant, controllers: Mapping[str, Any], cfg: Mapping[str, Any], frequency_hz: float,
                    reading: str, progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """One row per (controller, scenario, trial). A scenario's every trial and controller are members of one batch:
    trial k's push (its stride drawn from (seed, k)) and ADC noise seed (seed + k) for both controllers alike."""
    names = list(controllers)
    ticks = scenario_ticks(cfg, frequency_hz, plant.tick_s)
    trials = range(int(cfg["trials"]))
    per_trial = [robustness_scenarios(plant, cfg, frequency_hz, t) for t in trials]
    rows = []
    for k, sc in enumerate(per_trial[0]):
        members = [(t, n) for t in trials for n in names]
        r = plant.batch([controllers[n] for _, n in members], sc, ticks,
                        disturbances=[per_trial[t][k].disturbance for t, _ in members],
                        sensor_seeds=[int(cfg["seed"]) + t for t, _ in members])
        for i, (t, n) in enumerate(members):
            rows.append({"pitch": reading, "controller": n, "kind": sc.kind, "value": sc.value, "phase": sc.phase,
                         "trial": t, "survived": bool(not r.fell[i]), "fell_at_s": None if not r.fell[i] else float(r.fell_at_s[i]),
                         "distance_m": float(r.distance_m[i])})
        if progress:
            progress(k + 1, len(per_trial[0]))
    return rows


def robustness_cells(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (pitch, controller, kind, value, phase): trials, survival %, mean distance."""
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r["pitch"], r["controller"], r["kind"], r["value"], r["phase"]), []).append(r)
    return [{"pitch": k[0], "controller": k[1], "kind": k[2], "value": k[3], "phase": k[4], "trials": len(g),
             "survival_pct": 100.0 * float(np.mean([r["survived"] for r in g])),
             "mean_distance_m": float(np.mean([r["distance_m"] for r in g]))} for k, g in groups.items()]


def robustness_summary(cells: Sequence[Mapping[str, Any]], survive_pct: float, walk_fraction: float) -> list[dict[str, Any]]:
    """Per (pitch, controller): nominal, largest push survived (>= survive_pct of trials) per phase and direction, the
    slopes, frictions and step survived, the largest payload carried while walking (survived and >= walk_fraction of
    the nominal distance)."""
    out = []
    keys = sorted({(c["pitch"], c["controller"]) for c in cells})
    for pitch, ctl in keys:
        mine = [c for c in cells if c["pitch"] == pitch and c["controller"] == ctl]
        nominal = next((c for c in mine if c["kind"] == "nominal"), None)
        row: dict[str, Any] = {"pitch": pitch, "controller": ctl,
                               "nominal survival %": nominal["survival_pct"] if nominal else None,
                               "nominal distance (m)": nominal["mean_distance_m"] if nominal else None}
        pushes = [c for c in mine if c["kind"] == "push"]
        for sign, label in ((1, "+"), (-1, "-")):
            for phase in sorted({c["phase"] for c in pushes}):
                ok = [abs(c["value"]) for c in pushes if c["phase"] == phase and np.sign(c["value"]) == sign
                      and c["survival_pct"] >= survive_pct]
                if any(np.sign(c["value"]) == sign for c in pushes):
                    row[f"push {label} phase {phase:.3f}: largest survived (N s)"] = max(ok) if ok else 0.0
        for kind in ("slope", "friction", "step"):
            for c in sorted((c for c in mine if c["kind"] == kind), key=lambda c: c["value"]):
                row[f"{kind} {c['value']:g} survival %"] = c["survival_pct"]
        nominal_d = nominal["mean_distance_m"] if nominal else float("nan")
        carried = [c["value"] for c in mine if c["kind"] == "payload" and c["survival_pct"] >= survive_pct
                   and c["mean_distance_m"] >= walk_fraction * nominal_d]
        if any(c["kind"] == "payload" for c in mine):
            row["largest payload carried walking (fraction of mass)"] = max(carried) if carried else 0.0
        out.append(row)
    return out


def fell90_push(cells: Sequence[Mapping[str, Any]], pitch: str, open_name: str, closed_name: str) -> dict[str, Any]:
    """The issue's target: the smallest push (per direction, over all phases) that fells >= 90 % of the open loop's
    trials, and the closed loop's survival there."""
    out = {}
    for sign, label in ((1, "+"), (-1, "-")):
        mags = sorted({abs(c["value"]) for c in cells if c["kind"] == "push" and np.sign(c["value"]) == sign and c["pitch"] == pitch})
        for m in mags:
            def survival(name):
                g = [c for c in cells if c["pitch"] == pitch and c["controller"] == name and c["kind"] == "push"
                     and c["value"] == sign * m]
                return float(np.mean([c["survival_pct"] for c in g])) if g else float("nan")
            if survival(open_name) <= 10.0:
                out[label] = {"push_n_s": sign * m, "open_survival_pct": survival(open_name),
                              "closed_survival_pct": survival(closed_name)}
                break
        else:
            out[label] = None
    return out


# --- phase response and drive ------------------------------------------------------------------------------------

def phase_response(plant: Plant, controller, frequency_hz: float, cfg: Mapping[str, Any], joint: str = "left_hip"):
    """The phase-response curve (`cpg.physics.closed_loop.phase_response`, all runs in one batch): a push of
    ``cfg['push_n_s']`` begun at each of ``cfg['phases']`` phases of a period after ``cfg['push_after_s']``; the shift
    of `joint`'s command upward crossings ``cfg['measure_after_periods']`` periods after it, over ``cfg['measure_periods']``."""
    from cpg.physics.closed_loop import phase_response as physics_prc
    from cpg.physics.simulate import Disturbance

    push = Disturbance(push_n_s=float(cfg["push_n_s"]), push_at_s=0.0, push_duration_s=float(cfg["push_duration_s"]))
    r = physics_prc(plant.simulator(), controller, period_s=1.0 / frequency_hz, push=push, push_after_s=float(cfg["push_after_s"]),
                    phases=int(cfg["phases"]), measure_after_periods=float(cfg["measure_after_periods"]),
                    measure_periods=int(cfg["measure_periods"]), sensors=plant.sensor_settings(), joint=joint,
                    fall_hip_height_m=plant.fall_hip_height_m, fall_pitch_rad=plant.fall_pitch_rad, nthread=plant.nthread)
    return [{"phase": float(p), "push_at_s": float(a), "fell": bool(f), "phase_shift_periods": float(x)}
            for p, a, x, f in zip(r.phase, r.push_at_s, r.shift_periods, r.fell)]


def _command_times(commands) -> np.ndarray:
    return commands.t0_s + commands.tick_s * np.arange(len(commands.angles_deg))


def network_frequency(controller, level: float, ticks: int, joint: str = "left_hip", backend: str = "numba") -> float:
    """The network's own frequency (no physics) at a constant drive level: from `joint`'s command crossings over the
    second half of `ticks`."""
    from cpg.sim.backends import make_instance

    inst = make_instance(controller, backend=backend)
    j = controller.joint_names.index(joint)
    x = np.array([inst.tick({"drive": float(level)}).commands_deg[j] for _ in range(int(ticks))])
    t = controller.servo_tick_s * np.arange(1, len(x) + 1)
    from cpg.physics.closed_loop import upward_crossings

    half = x[len(x) // 2:]
    if np.ptp(half) < MIN_SWING_DEG:
        return float("nan")
    c = upward_crossings(t[len(x) // 2:], half)
    return float(1.0 / np.mean(np.diff(c))) if len(c) >= 3 else float("nan")


def drive_map(controller, levels: Sequence[float], ticks: int) -> list[dict[str, float]]:
    return [{"drive": float(v), "frequency_hz": network_frequency(controller, v, ticks)} for v in levels]


def monotone_stretch(mapping: Sequence[Mapping[str, float]]) -> list[tuple[float, float]]:
    """The map's (drive, frequency) points around the drive nearest 0 over which the frequency is finite and strictly
    monotone in the drive (beyond it the oscillator stops or changes mode)."""
    pts = sorted((float(m["drive"]), float(m["frequency_hz"])) for m in mapping)
    if not pts:
        return []
    k0 = int(np.argmin([abs(d) for d, _ in pts]))
    if not np.isfinite(pts[k0][1]):
        return []
    def ok(a, b, sign):  # may the stretch grow from a to b (f's change of sign `sign`, 0: any)?
        return bool(np.isfinite(b[1]) and b[1] != a[1] and (sign == 0 or np.sign(b[1] - a[1]) == sign))

    sign, hi, lo = 0.0, k0, k0  # sign: of df / d(drive)
    while hi + 1 < len(pts) and ok(pts[hi], pts[hi + 1], sign):
        sign, hi = np.sign(pts[hi + 1][1] - pts[hi][1]), hi + 1
    while lo - 1 >= 0 and ok(pts[lo], pts[lo - 1], -sign):
        sign, lo = sign or -np.sign(pts[lo - 1][1] - pts[lo][1]), lo - 1
    return pts[lo:hi + 1]


def level_for(mapping: Sequence[Mapping[str, float]], frequency_hz: float) -> tuple[float, bool]:
    """The drive level giving `frequency_hz` by linear interpolation on the measured map's monotone stretch around
    drive 0; (level, reachable). Beyond the stretch's range: its nearest end, reachable False."""
    pts = monotone_stretch(mapping)
    if len(pts) < 2:
        return 0.0, False
    d, f = np.array(pts).T
    order = np.argsort(f)
    f_sorted, d_sorted = f[order], d[order]
    if not f_sorted[0] <= frequency_hz <= f_sorted[-1]:
        return float(d_sorted[0] if frequency_hz < f_sorted[0] else d_sorted[-1]), False
    return float(np.interp(frequency_hz, f_sorted, d_sorted)), True


def stride_frequencies(commands, joint: str = "left_hip") -> tuple[np.ndarray, np.ndarray]:
    """(time of each stride's end, its frequency) from `joint`'s command upward crossings."""
    from cpg.physics.closed_loop import upward_crossings

    c = upward_crossings(_command_times(commands), commands.angles_deg[:, JOINTS.index(joint)])
    return c[1:], 1.0 / np.diff(c)


def strides_to_settle(ends_s: np.ndarray, freq_hz: np.ndarray, start_s: float, stop_s: float, target_hz: float,
                      tolerance: float, hold: int = 2) -> int | None:
    """Strides after `start_s` until `hold` consecutive strides are within `tolerance` (fraction) of the target; None:
    never before `stop_s`."""
    inside = [(t, abs(f - target_hz) <= tolerance * target_hz) for t, f in zip(ends_s, freq_hz) if start_s < t <= stop_s]
    run = 0
    for k, (_, ok) in enumerate(inside):
        run = run + 1 if ok else 0
        if run >= hold:
            return k + 1 - hold + 1
    return None


def speed_change(plant: Plant, controller, mapping: Sequence[Mapping[str, float]], targets_hz: Sequence[float],
                 segment_s: float, tolerance: float) -> dict[str, Any]:
    """Item 5: one closed-loop run whose drive steps through the levels that give `targets_hz` (each `segment_s`);
    per segment the level, whether the map reaches the target, where it settles (the mean of its last two strides),
    the strides until two in a row are within `tolerance` of that, the settled frequency against the target; and
    whether it fell."""
    from cpg.physics.closed_loop import run_closed_loop

    levels = [level_for(mapping, f) for f in targets_hz]
    schedule = [lv for lv, _ in levels]

    def drive(t_s: float) -> float:
        return schedule[min(int(t_s // segment_s), len(schedule) - 1)]

    run = run_closed_loop(plant.simulator(), controller, duration_s=segment_s * len(targets_hz), drive=drive,
                          **_closed_loop_kw(plant))
    ends, freq = stride_frequencies(run.commands)
    segments = []
    for k, (f, (lv, ok)) in enumerate(zip(targets_hz, levels)):
        start, stop = k * segment_s, (k + 1) * segment_s
        inside = freq[(ends > start) & (ends <= stop)]
        final = float(np.mean(inside[-2:])) if len(inside) else float("nan")  # where the segment settles: its last 2 strides
        segments.append({"target_hz": float(f), "drive": lv, "reachable": ok, "settled_hz": final,
                         "strides_to_settle": strides_to_settle(ends, freq, start, stop, final, tolerance) if len(inside) else None,
                         "settled_vs_target": final / float(f) - 1.0, "last_stride_hz": float(inside[-1]) if len(inside) else float("nan")})
    fell = run.trajectory.fell_at_s
    return {"segments": segments, "fell_at_s": fell, "stride_end_s": ends.tolist(), "stride_hz": freq.tolist(),
            "segment_s": segment_s}


# --- config checks ------------------------------------------------------------------------------------------------

def check_closed_loop_config(cfg: Mapping[str, Any], gaits: Sequence[str]) -> None:
    """What the schema cannot say: every base is a physics gait, the GA settings build, the sensor settings hold,
    pulse inputs are sensors. (Neuron names are checked against each base's controller file when it is read.)"""
    from cpg.physics.sensors import SensorSettings
    from cpg.search.ga import search_from_settings

    for base in cfg["bases"]:
        if base not in gaits:
            raise UserError(f"closed_loop.bases.{base}: not a physics gait; the gaits are {', '.join(gaits) or '(none)'}")
        for name in (cfg["bases"][base].get("pulses") or {}):
            if name not in input_names(JOINTS) or name == "drive":
                raise UserError(f"closed_loop.bases.{base}.pulses.{name}: not a sensor input")
    for base in cfg["robustness"]["bases"]:
        if base not in cfg["bases"]:
            raise UserError(f"closed_loop.robustness.bases: {base!r} is not one of closed_loop.bases ({', '.join(cfg['bases'])})")
    for base in cfg["ablation"]["bases"]:
        if not (cfg["bases"].get(base) or {}).get("pitch_ablation"):
            raise UserError(f"closed_loop.ablation.bases: {base!r} needs closed_loop.bases.{base}.pitch_ablation (its pitch gains)")
    search_from_settings(cfg["ga"], -np.inf, int(cfg["max_generations"]), "closed_loop.ga")
    try:
        SensorSettings(**cfg["sensors"])
    except UserError as exc:
        raise UserError(f"closed_loop.sensors: {exc}") from None


# --- what the stage's scripts share -------------------------------------------------------------------------------

def plant_from_config(physics_cfg: Mapping[str, Any], cfg: Mapping[str, Any], pitch: str, geometry_path, servos_path) -> Plant:
    """The contact model of ``physics`` in reading `pitch`, with the stage's sensors and threads."""
    from cpg.physics.evaluate import settings_from_config
    from cpg.physics.sensors import SensorSettings
    from cpg.robot import load_geometry, load_servos

    return Plant(load_geometry(geometry_path), load_servos(servos_path, physics_cfg["supply_v"]),
                 settings_from_config(physics_cfg, pitch=pitch), float(physics_cfg["fall_hip_height_m"]),
                 float(np.radians(physics_cfg["fall_pitch_deg"])), SensorSettings(**cfg["sensors"]), int(cfg["nthread"]))


def base_genome(cfg: Mapping[str, Any], base: str, ctl, source: str, ablation: bool = False) -> Genome:
    """A base's genome; `ablation`: with the body-pitch gains of ``pitch_ablation`` (heard on 'drive', `PitchSensor`)."""
    raw = cfg["bases"][base]
    return genome_from_config(raw, ctl.network.names, f"closed_loop.bases.{base}", raw.get("drive"), source,
                              raw.get("pitch_ablation") or () if ablation else ())


def zero_feedback(cfg: Mapping[str, Any], base: str, ctl, source: str):
    """The base with its genome's inputs at zero (and the drive input): the open loop's bits with a drive to hear."""
    genome = base_genome(cfg, base, ctl, source)
    return genome.controller(ctl, genome.zero())


def history_rows(result: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The fitness history CSV: per generation the GA's own record (its best includes the elite, judged on the sample
    it was bred on) beside this stage's (the generation's new members and the open loop on its sample)."""
    h = result["history"]
    rows = []
    for k, g in enumerate(result["generations"]):
        rows.append({**g, "ga_best_fitness": float(h["best_fitness"][k]), "ga_evaluations": int(h["evaluations"][k]),
                     "ga_mutation_sigma": float(h["mutation_sigma"][k]), "ga_success_rate": float(h["success_rate"][k])})
    return rows


def drive_input_neurons(cfg: Mapping[str, Any], base: str) -> list[str] | None:
    d = cfg["bases"][base].get("drive")
    return list(d["neurons"]) if d else None


def same_push_runs(plant: Plant, controllers: Mapping[str, Any], cfg: Mapping[str, Any], seconds: float) -> dict[str, Any]:
    """The videos' runs: every controller closed loop through the same push (``cfg``: the PRC's impulse, at phase 0
    after ``push_after_s``), `seconds` long; label -> ClosedLoopRun."""
    from cpg.physics.closed_loop import run_closed_loop
    from cpg.physics.simulate import Disturbance

    dist = Disturbance(push_n_s=float(cfg["push_n_s"]), push_at_s=float(cfg["push_after_s"]),
                       push_duration_s=float(cfg["push_duration_s"]))
    return {label: run_closed_loop(plant.simulator(), ctl, duration_s=float(cfg["push_after_s"]) + seconds, disturbance=dist,
                                   **_closed_loop_kw(plant)) for label, ctl in controllers.items()}


def _closed_loop_kw(plant: Plant) -> dict[str, Any]:
    """run_closed_loop's sensors and fall rule from the plant (the config's), and the stop after a fall."""
    return {"sensors": plant.sensor_settings(), "fall_hip_height_m": plant.fall_hip_height_m,
            "fall_pitch_rad": plant.fall_pitch_rad, "stop_after_fall_s": STOP_AFTER_FALL_S}


def drive_response(plant: Plant, controller, levels: Sequence[float] | None, cfg: Mapping[str, Any],
                   zero_feedback=None) -> dict[str, Any]:
    """Item 5 for a base with drive levels: the drive -> frequency map and the speed-change run (and, given, the same
    run of the zero-feedback controller: the open loop with the drive); without levels an empty result."""
    if not levels:
        return {"map": [], "run": {"stride_end_s": [], "stride_hz": [], "segments": [], "segment_s": 1.0, "fell_at_s": None}}
    mapping = drive_map(controller, levels, cfg["map_ticks"])
    out = {"map": mapping, "run": speed_change(plant, controller, mapping, cfg["targets_hz"], cfg["segment_s"], cfg["tolerance"])}
    if zero_feedback is not None:
        out["zero_feedback_run"] = speed_change(plant, zero_feedback, mapping, cfg["targets_hz"], cfg["segment_s"],
                                                cfg["tolerance"])
    return out
