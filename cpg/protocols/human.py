"""A spiking controller whose filtered output follows a human joint (SPEC 7, thesis 15.2, 16.4).

Network (thesis Figure 54): a half-centre CPG1 <-> CPG2 and six "motor" neurons with
CPG1's parameters except their tonic input: CPG3..CPG5 inhibited by CPG1, CPG6..CPG8 by
CPG2. The joint signal is ``sum_k A_k * spikes_k``, low-passed (two RC stages fc1, fc2;
A = B = 0 in the filter, as the thesis' 20 genes have no place for them) and scaled
into the human joint's range. 20 genes, in `GENE_NAMES` order: a3..a8, the six
inhibitions, A3..A8, fc1, fc2.

Fitness: simulate two periods 0 .. 2T (T = 1/f), scale the filtered signal by the
extremes of its second period, sample that period at the n instants of one human period
and return the mean squared error in deg^2.

Choices where the thesis is silent (docs/human_controller.md):
- the second period is the steps round(T/h) .. the run's last (floor(2T/h)); its
  extremes set the scale (as `cpg.readout.angles` does with scale_from_s = T); sample k of the
  human period (time k/(n f)) is compared with step round((T + k/(n f)) / h);
- the scaling range is the human target's own [min, max], so a perfect shape scores 0;
- a member that diverges or whose weighted sum never moves scores +inf;
- a pruned neuron is removed from the network; in the 20-gene vector its A is set to 0
  (so "the summer ignores it" stays true of the vector) and its a and I are kept as they
  were, unused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.io.tables import read_records, record_number
from cpg.readout.angles import Joint, JointMapping, summed_signals
from cpg.readout.filter import FilterParams, lowpass_members
from cpg.readout.scaling import apply_scale, calibrate
from cpg.gait import GaitCycle, sample_cycle
from cpg.search.ga import BreederGA, Search, Termination, GAResult, Problem
from cpg.model.network import PARAM_FIELDS, Connection, Network, Neuron
from cpg.search.objectives import gene_array
from cpg.sim.kernel import SimResult, simulate_population, steps_for
from cpg.model.controller import Controller
from cpg.protocols.controller_design import Limits, design_controller

HCO = ("CPG1", "CPG2")
MOTOR_NEURONS = ("CPG3", "CPG4", "CPG5", "CPG6", "CPG7", "CPG8")
#: The half-centre neuron that inhibits each motor neuron (Figure 54).
INHIBITOR = {"CPG3": "CPG1", "CPG4": "CPG1", "CPG5": "CPG1", "CPG6": "CPG2", "CPG7": "CPG2", "CPG8": "CPG2"}
NEURON_NUMBERS = tuple(int(m[3:]) for m in MOTOR_NEURONS)
TONIC_GENES = tuple(f"a{k}" for k in NEURON_NUMBERS)
WEIGHT_GENES = tuple(f"I{INHIBITOR[m][3:]}_{m[3:]}" for m in MOTOR_NEURONS)
SUMMER_GENES = tuple(f"A{k}" for k in NEURON_NUMBERS)
FILTER_GENES = ("fc1_hz", "fc2_hz")
GENE_NAMES = TONIC_GENES + WEIGHT_GENES + SUMMER_GENES + FILTER_GENES
N_MOTOR = len(MOTOR_NEURONS)
JOINTS = ("hip", "knee")
LEGS = ("left", "right")
OTHER_HCO = {"CPG1": "CPG2", "CPG2": "CPG1"}


def _gene(name: str) -> int:
    return GENE_NAMES.index(name)


def motor_gene_indices(neuron: str) -> tuple[int, int, int]:
    """Indices of (a_k, I_k, A_k) of one motor neuron in the 20-gene vector."""
    k = MOTOR_NEURONS.index(neuron)
    return k, N_MOTOR + k, 2 * N_MOTOR + k


# ----------------------------------------------------------------------------- inputs


@dataclass(frozen=True)
class HalfCentre:
    """The shared oscillator: one IFA2 parameter set for CPG1 and CPG2 and their mutual weight."""

    vthresh: float
    a: float
    b: float
    ginc: float
    d: float
    tau: float
    c: float
    t_reset: float
    weight: float
    frequency_hz: float

    def row(self, a: float | None = None) -> tuple[float, ...]:
        """Parameters in PARAM_FIELDS order (tonic input replaced by `a` for motor neurons)."""
        return (self.vthresh, self.a if a is None else a, self.b, self.ginc, self.d, self.tau, self.c, self.t_reset)


def load_table07(path: str | Path, t_reset: float, frequency_hz: float = 1.5) -> HalfCentre:
    """The thesis' 1.5 Hz half-centre (table07) with the IFA2 reset time SPEC 7 gives (0.3 s)."""
    line, rec = read_records(path)[0]
    v = {c: record_number(path, line, rec, c) for c in ("vthresh", "c", "b", "a", "ginc", "d", "tau", "I12")}
    return HalfCentre(v["vthresh"], v["a"], v["b"], v["ginc"], v["d"], v["tau"], v["c"], float(t_reset), v["I12"],
                      float(frequency_hz))


def load_stage1_row(path: str | Path, frequency_hz: float) -> HalfCentre:
    """The stage-1 GA's oscillator for `frequency_hz` (t_reset = 11/(24 f), as stage 1 evolved it)."""
    rows = read_records(path)
    for r, rec in rows:
        if abs(record_number(path, r, rec, "frequency_hz") - frequency_hz) < 1e-9:
            v = {c: record_number(path, r, rec, c) for c in ("vthresh", "a", "b", "ginc", "d", "tau", "I12")}
            return HalfCentre(v["vthresh"], v["a"], v["b"], v["ginc"], v["d"], v["tau"], 0.0,
                              11.0 / (24.0 * frequency_hz), v["I12"], float(frequency_hz))
    found = ", ".join(rec.get("frequency_hz", "?") for _, rec in rows)
    raise UserError(f"{path}: no oscillator for {frequency_hz:g} Hz (rows have frequency_hz {found})")


def load_initial_genes(path: str | Path, column: str = "initial_hip_and_knee") -> np.ndarray:
    """The 20 genes of one column of table16, in GENE_NAMES order."""
    rows = read_records(path)
    by_name = {rec.get("parameter"): (r, rec) for r, rec in rows}
    genes = np.empty(len(GENE_NAMES))
    for g, name in enumerate(GENE_NAMES):
        if name not in by_name:
            raise UserError(f"{path}: no row for gene {name!r} (column 'parameter')")
        r, rec = by_name[name]
        genes[g] = record_number(path, r, rec, column)
    return genes


@dataclass(frozen=True)
class Target:
    """One period of a human joint, time-scaled to the controller's frequency."""

    joint: str
    leg: str
    frequency_hz: float
    t_s: np.ndarray  # (n,) k / (n f)
    angle_deg: np.ndarray  # (n,)

    @property
    def period_s(self) -> float:
        return 1.0 / self.frequency_hz

    @property
    def n(self) -> int:
        return len(self.t_s)

    @property
    def range_deg(self) -> tuple[float, float]:
        return float(self.angle_deg.min()), float(self.angle_deg.max())


def samples_per_period(frequency_hz: float, spacing_s: float) -> int:
    """n = round(period / spacing): 1.5 Hz and 10 ms give the thesis' 67."""
    if not (math.isfinite(spacing_s) and spacing_s > 0):
        raise UserError(f"human: sample spacing must be > 0 s, got {spacing_s!r}")
    n = int(round(1.0 / (frequency_hz * spacing_s)))
    if n < 4:
        raise UserError(f"human: {spacing_s:g} s spacing leaves {n} samples per {1 / frequency_hz:g} s period (need >= 4)")
    return n


def make_target(cycle: GaitCycle, leg: str, joint: str, frequency_hz: float, spacing_s: float) -> Target:
    """The fitness' target: `leg`'s `joint` over one period at `frequency_hz`, n samples."""
    if joint not in JOINTS:
        raise UserError(f"human: joint {joint!r} is not one of {', '.join(JOINTS)}")
    n = samples_per_period(frequency_hz, spacing_s)
    t, angle = sample_cycle(cycle, frequency_hz, n, leg, joint)
    return Target(joint=joint, leg=leg, frequency_hz=float(frequency_hz), t_s=t, angle_deg=angle)


# ----------------------------------------------------------------------------- network


def _check_survivors(survivors: Sequence[str]) -> tuple[str, ...]:
    survivors = tuple(survivors)
    unknown = [s for s in survivors if s not in MOTOR_NEURONS]
    if unknown or len(set(survivors)) != len(survivors) or not survivors:
        raise UserError(f"human: survivors must be distinct names among {', '.join(MOTOR_NEURONS)}, got {survivors}")
    return tuple(m for m in MOTOR_NEURONS if m in survivors)


def population_arrays(hco: HalfCentre, genes: np.ndarray, survivors: Sequence[str] = MOTOR_NEURONS):
    """(params (P, n, 8), weights (P, n, n)) of the Figure 54 network, HCO first, survivors after."""
    genes = gene_array(genes, GENE_NAMES, "genes", UserError)
    survivors = _check_survivors(survivors)
    P, n = genes.shape[0], 2 + len(survivors)
    params = np.empty((P, n, len(PARAM_FIELDS)))
    params[:] = hco.row()
    weights = np.zeros((P, n, n))
    weights[:, 0, 1] = weights[:, 1, 0] = hco.weight
    for i, m in enumerate(survivors, start=2):
        a_idx, w_idx, _ = motor_gene_indices(m)
        params[:, i, 1] = genes[:, a_idx]
        weights[:, HCO.index(INHIBITOR[m]), i] = genes[:, w_idx]
    return params, weights


def build_network(hco: HalfCentre, genes, survivors: Sequence[str] = MOTOR_NEURONS, name: str = "human") -> Network:
    """One Figure 54 network (survivors only) as a `Network`."""
    genes = gene_array(genes, GENE_NAMES, "genes", UserError)[0]
    survivors = _check_survivors(survivors)
    neurons = [Neuron(nm, *hco.row()) for nm in HCO]
    links = [Connection("CPG1", "CPG2", hco.weight), Connection("CPG2", "CPG1", hco.weight)]
    for m in survivors:
        a_idx, w_idx, _ = motor_gene_indices(m)
        neurons.append(Neuron(m, *hco.row(a=float(genes[a_idx]))))
        links.append(Connection(INHIBITOR[m], m, float(genes[w_idx])))
    return Network(neurons=tuple(neurons), connections=tuple(links), name=name)


# ----------------------------------------------------------------------------- readout


def mse(target: np.ndarray, simulated: np.ndarray) -> np.ndarray:
    """sum_k (human_k - sim_k)^2 / n along the last axis (deg^2)."""
    diff = np.asarray(target, dtype=np.float64) - np.asarray(simulated, dtype=np.float64)
    return np.mean(diff * diff, axis=-1)


@dataclass(frozen=True)
class Window:
    """Where the fitness looks: the second period's steps and the target's sample steps."""

    n_steps: int  # simulated steps, 0 .. 2T
    ref_start: int  # first step of the second period
    ref_stop: int  # one past the run's last step (the scale's reference runs to the end)
    sample_steps: np.ndarray  # (n,) step compared with each target sample

    @classmethod
    def for_target(cls, target: Target, h: float) -> "Window":
        T = target.period_s
        start, stop = fitness_window_steps(T, h)
        n_steps = stop
        sample = np.rint((T + target.t_s) / h).astype(np.int64)
        return cls(n_steps=n_steps, ref_start=start, ref_stop=stop, sample_steps=np.minimum(sample, n_steps - 1))


@dataclass
class Evaluation:
    """Everything one fitness call computed, kept for figures and files."""

    mse: np.ndarray  # (P,) deg^2 (+inf for failed members)
    angle: np.ndarray  # (P, S) scaled joint angle at every 2 ms step
    summed: np.ndarray  # (P, S) weighted spike sum before the filter
    sampled: np.ndarray  # (P, n) the angle at the target's instants
    result: SimResult


@dataclass(frozen=True)
class ControllerFitness:
    """The SPEC 7 fitness of one joint for networks with the given survivors (batched)."""

    hco: HalfCentre
    target: Target
    survivors: tuple[str, ...] = MOTOR_NEURONS
    h: float = 0.002
    window: Window = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "survivors", _check_survivors(self.survivors))
        object.__setattr__(self, "window", Window.for_target(self.target, self.h))

    def evaluate(self, genes, *, n_steps: int | None = None, traces: bool = False) -> Evaluation:
        """Simulate, sum, filter, scale (by the second period) and score a population."""
        genes = gene_array(genes, GENE_NAMES, "genes", UserError)
        win = self.window
        steps = win.n_steps if n_steps is None else max(int(n_steps), win.n_steps)
        params, weights = population_arrays(self.hco, genes, self.survivors)
        result = simulate_population(params, weights, steps, h=self.h, traces=traces)
        A = genes[:, [motor_gene_indices(m)[2] for m in self.survivors]]
        summed = summed_signals(result.raster[:, :, 2:], A)
        failed = (result.diverged[:, 0] >= 0) | ~(summed != 0).any(axis=1)
        summed[failed] = 0.0
        y = lowpass_members(summed, self.h, genes[:, _gene("fc1_hz")], genes[:, _gene("fc2_hz")])
        lo, hi = self.target.range_deg
        positive, negative = calibrate(y[:, win.ref_start:win.ref_stop])
        angle = apply_scale(y, lo, hi, positive[:, None], negative[:, None])
        sampled = angle[:, win.sample_steps]
        score = mse(self.target.angle_deg, sampled)
        score[failed | ~np.isfinite(score)] = np.inf
        return Evaluation(mse=score, angle=angle, summed=summed, sampled=sampled, result=result)

    def __call__(self, genes) -> np.ndarray:
        return self.evaluate(genes).mse


# ----------------------------------------------------------------------------- search


@dataclass
class Optimised:
    genes: np.ndarray  # (20,)
    mse: float
    ga: GAResult


def optimise(fitness: ControllerFitness, start: np.ndarray, ga: Search, rng: np.random.Generator) -> Optimised:
    """Run the GA over the live genes (a, I, A of the survivors; fc1, fc2) from `start`.

    Genes of pruned neurons are held fixed; the GA's elitism keeps the start's fitness
    as an upper bound, since the start is member 0 of generation 1.
    """
    start = gene_array(start, GENE_NAMES, "start genes", UserError)[0]
    live = [i for m in fitness.survivors for i in motor_gene_indices(m)] + [_gene(g) for g in FILTER_GENES]
    live = sorted(live)

    def objective(sub: np.ndarray) -> np.ndarray:
        full = np.repeat(start[None], sub.shape[0], axis=0)
        full[:, live] = sub
        return fitness(full)

    problem = Problem(objective=objective, gene_names=tuple(GENE_NAMES[i] for i in live))
    res = ga.minimise(problem, start[live], rng)
    genes = start.copy()
    genes[live] = res.best_genes
    return Optimised(genes=genes, mse=res.best_fitness, ga=res)


def small_summer_weights(genes: np.ndarray, survivors: Sequence[str], fraction: float) -> tuple[str, ...]:
    """Survivors whose |A_k| < fraction * max |A| (the pruning candidates of Figure 55)."""
    A = np.array([abs(genes[motor_gene_indices(m)[2]]) for m in survivors])
    return tuple(m for m, a in zip(survivors, A) if a < fraction * A.max())


@dataclass(frozen=True)
class PruneRound:
    """One pass of Figure 55: which neurons went, and the MSE before and after re-optimising."""

    round: int
    removed: tuple[str, ...]
    survivors_before: tuple[str, ...]
    mse_before: float  # the current network
    mse_removed: float  # the neurons removed, nothing re-optimised
    mse_after: float  # after re-optimisation
    generations: int
    accepted: bool


def prune(
    genes: np.ndarray,
    survivors: Sequence[str],
    current_mse: float,
    evaluate: Callable[[np.ndarray, tuple[str, ...]], float],
    reoptimise: Callable[[np.ndarray, tuple[str, ...]], tuple[np.ndarray, float, int]],
    *,
    fraction: float = 0.1,
    accept_below: float = 14.0,
) -> tuple[np.ndarray, tuple[str, ...], float, list[PruneRound]]:
    """Figure 55: remove |A_k| < fraction max|A|, re-optimise, keep while MSE < accept_below.

    Stops when no neuron qualifies, when one neuron is left, or at the first rejected
    round (the previous network is kept). ``evaluate(genes, survivors)`` scores one
    network; ``reoptimise(genes, survivors)`` returns (genes, mse, generations).
    """
    genes = np.array(genes, dtype=np.float64)
    survivors = _check_survivors(survivors)
    rounds: list[PruneRound] = []
    while len(survivors) > 1:
        removed = small_summer_weights(genes, survivors, fraction)
        if not removed:
            break
        kept = tuple(m for m in survivors if m not in removed)
        candidate = genes.copy()
        for m in removed:
            candidate[motor_gene_indices(m)[2]] = 0.0
        mse_removed = evaluate(candidate, kept)
        new_genes, new_mse, generations = reoptimise(candidate, kept)
        accepted = bool(new_mse < accept_below)
        rounds.append(PruneRound(len(rounds) + 1, removed, survivors, current_mse, mse_removed, new_mse,
                                 generations, accepted))
        if not accepted:
            break
        genes, survivors, current_mse = np.array(new_genes, dtype=np.float64), kept, float(new_mse)
    return genes, survivors, current_mse, rounds


def drop_weakest(genes: np.ndarray, survivors: Sequence[str], shares: Mapping[str, float]) -> tuple[np.ndarray, tuple[str, ...]]:
    """Remove the survivor with the smallest summer share (beyond the thesis: to meet a neuron budget)."""
    survivors = _check_survivors(survivors)
    weakest = min(survivors, key=lambda m: shares[m])
    genes = np.array(genes, dtype=np.float64)
    genes[motor_gene_indices(weakest)[2]] = 0.0
    return genes, tuple(m for m in survivors if m != weakest)


def summer_shares(genes: np.ndarray, survivors: Sequence[str], raster: np.ndarray) -> dict[str, float]:
    """Each survivor's share of the summer, |A_k| * (its spikes) / sum over survivors (Figures 77-78).

    raster: (S, 2 + len(survivors)) of one member, HCO first. The share is of the total
    absolute weighted spike count, i.e. of how much each neuron moves the summed signal.
    """
    survivors = _check_survivors(survivors)
    counts = raster[:, 2:].sum(axis=0).astype(np.float64)
    mass = np.array([abs(genes[motor_gene_indices(m)[2]]) for m in survivors]) * counts
    total = mass.sum()
    return {m: float(x / total) if total > 0 else 0.0 for m, x in zip(survivors, mass)}


@dataclass(frozen=True)
class Protocol:
    """How one joint is evolved: the thesis' protocol, then (optionally) our refinement."""

    threshold: float = 7.5  # deg^2, GA stop
    max_generations: int = 20
    prune_fraction: float = 0.1
    accept_below: float = 14.0  # deg^2, keep a pruned network only below this
    ga: Mapping[str, float] = field(default_factory=dict)  # other BreederGA settings (population, sigma, ...)
    refine: bool = True
    refine_threshold: float = 5.0
    refine_generations: int = 300
    refine_restarts: int = 3
    refine_ga: Mapping[str, float] = field(default_factory=dict)  # BreederGA settings that differ when refining
    max_neurons: int = 6


@dataclass
class Stage:
    """A network reached by one part of the protocol."""

    genes: np.ndarray
    survivors: tuple[str, ...]
    mse: float
    generations: int  # GA generations spent by this part


@dataclass
class JointRun:
    evolved: Stage  # full Figure 54 network after the first GA run
    pruned: Stage  # after Figure 55 (the thesis protocol's result)
    rounds: list[PruneRound]
    refined: Stage | None  # after our refinement, if enabled
    history: list[dict]  # one row per GA generation: part, run, generation, best, median, sigma

    @property
    def final(self) -> Stage:
        return self.refined if self.refined is not None else self.pruned


def evolve_joint(hco: HalfCentre, target: Target, initial: np.ndarray, protocol: Protocol,
                 rng: np.random.Generator, log: Callable[[str], None] = lambda s: None) -> JointRun:
    """SPEC 7 for one joint: evolve the full network, prune (Figure 55), then refine.

    Refinement (beyond the thesis): while more than ``max_neurons`` survive, remove the
    neuron with the smallest summer share; at every size run the GA ``refine_restarts``
    times in a row (each restart re-spreads a population around the best so far) for at
    most ``refine_generations`` generations, stopping below ``refine_threshold``, with the
    GA settings ``ga`` updated by ``refine_ga`` (the thesis protocol uses ``ga`` alone).
    """
    history: list[dict] = []
    thesis_ga = Search(BreederGA(**protocol.ga), Termination(protocol.threshold, protocol.max_generations))

    def run(part: str, genes, survivors, ga: Search) -> Optimised:
        res = optimise(ControllerFitness(hco, target, survivors), genes, ga, rng)
        k = sum(1 for row in history if row["part"] == part and row["generation"] == 1)
        for g, best, med, sigma in zip(res.ga.history["generation"], res.ga.history["best_fitness"],
                                       res.ga.history["median_fitness"], res.ga.history["mutation_sigma"]):
            history.append({"part": part, "run": k, "neurons": len(survivors), "generation": int(g),
                            "best_mse": float(best), "median_mse": float(med), "sigma": float(sigma)})
        log(f"{target.joint} {part} run {k}: {len(survivors)} neurons, MSE {res.mse:.3f} deg^2 "
            f"after {res.ga.generations} generations")
        return res

    first = run("evolve", initial, MOTOR_NEURONS, thesis_ga)
    evolved = Stage(first.genes, MOTOR_NEURONS, first.mse, first.ga.generations)

    def evaluate(genes, survivors):
        return float(ControllerFitness(hco, target, survivors)(genes)[0])

    def reoptimise(genes, survivors):
        res = run("prune", genes, survivors, thesis_ga)
        return res.genes, res.mse, res.ga.generations

    genes, survivors, current, rounds = prune(first.genes, MOTOR_NEURONS, first.mse, evaluate, reoptimise,
                                              fraction=protocol.prune_fraction, accept_below=protocol.accept_below)
    pruned = Stage(genes, survivors, current, sum(r.generations for r in rounds))
    for r in rounds:
        log(f"{target.joint} prune round {r.round}: removed {', '.join(r.removed)}; MSE {r.mse_before:.3f} -> "
            f"{r.mse_removed:.3f} (removed) -> {r.mse_after:.3f} (re-optimised): "
            f"{'kept' if r.accepted else 'reverted'}")
    refined = None
    if protocol.refine:
        refine_ga = Search(BreederGA(**{**protocol.ga, **protocol.refine_ga}), Termination(protocol.refine_threshold, protocol.refine_generations))
        spent = 0
        while True:
            for _ in range(protocol.refine_restarts):
                res = run("refine", genes, survivors, refine_ga)  # elitism: never worse than the start
                spent += res.ga.generations
                genes, current = res.genes, res.mse
                if current < protocol.refine_threshold:
                    break
            if len(survivors) <= protocol.max_neurons:
                break
            ev = ControllerFitness(hco, target, survivors).evaluate(genes)
            genes, survivors = drop_weakest(genes, survivors, summer_shares(genes, survivors, ev.result.raster[0]))
            current = float(ControllerFitness(hco, target, survivors)(genes)[0])
        refined = Stage(genes, survivors, current, spent)
    return JointRun(evolved, pruned, rounds, refined, history)


def protocol_from_config(section: Mapping, joint: str) -> Protocol:
    """The `Protocol` of one joint from the config's ``human`` section."""
    refine = section["refine"]
    return Protocol(
        threshold=float(section["threshold_deg2"]), max_generations=int(section["max_generations"]),
        prune_fraction=float(section["prune_fraction"]), accept_below=float(section["accept_below_deg2"]),
        ga=dict(section["ga"]), refine=bool(refine["enabled"]), refine_threshold=float(refine["threshold_deg2"]),
        refine_generations=int(refine["max_generations"]), refine_restarts=int(refine["restarts"]),
        refine_ga=dict(refine["ga"]),
        max_neurons=int(refine["max_neurons"][joint]),
    )


def hco_from_config(section: Mapping) -> HalfCentre:
    """The half-centre the config names: table07 (1.5 Hz only) or the stage-1 row for frequency_hz."""
    f = float(section["frequency_hz"])
    if section["hco"] == "table07":
        if abs(f - 1.5) > 1e-9:
            raise UserError(f"human.hco: table07 is a 1.5 Hz oscillator but human.frequency_hz is {f:g}; "
                            f"use hco: stage1 for other frequencies")
        return load_table07(section["hco_table07"], float(section["t_reset_s"]), f)
    return load_stage1_row(section["stage1_table"], f)


def joint_rng(seed: int, joint: str) -> np.random.Generator:
    """One generator per (seed, joint): hip and knee runs are independent and reproducible."""
    return np.random.default_rng([int(seed), JOINTS.index(joint)])


def _stage_dict(stage: Stage) -> dict:
    return {"genes": dict(zip(GENE_NAMES, map(float, stage.genes))), "survivors": list(stage.survivors),
            "mse_deg2": float(stage.mse), "generations": int(stage.generations)}


def run_record(run: JointRun, target: Target, seed: int) -> dict:
    """A JSON-ready summary of one joint's evolution (genes as full-precision floats)."""
    return {
        "joint": target.joint, "leg": target.leg, "frequency_hz": target.frequency_hz, "seed": int(seed),
        "n_samples": target.n, "range_deg": list(target.range_deg),
        "target": {"t_s": target.t_s.tolist(), "angle_deg": target.angle_deg.tolist()},
        "evolved": _stage_dict(run.evolved), "pruned": _stage_dict(run.pruned),
        "refined": None if run.refined is None else _stage_dict(run.refined),
        "final": "pruned" if run.refined is None else "refined",
        "prune_rounds": [{"round": r.round, "removed": list(r.removed), "survivors_before": list(r.survivors_before),
                          "mse_before_deg2": r.mse_before, "mse_removed_deg2": r.mse_removed,
                          "mse_after_deg2": r.mse_after, "generations": r.generations, "accepted": r.accepted}
                         for r in run.rounds],
    }


def controller_from_record(record: Mapping, stage: str | None = None) -> JointController:
    """The `JointController` of a `run_record` (its final stage unless `stage` is named)."""
    st = record[stage or record["final"]]
    if st is None:
        raise UserError(f"human run record of {record.get('joint')!r} has no {stage!r} stage")
    genes = np.array([st["genes"][g] for g in GENE_NAMES], dtype=np.float64)
    return JointController(record["joint"], tuple(st["survivors"]), genes, tuple(record["range_deg"]))


# ----------------------------------------------------------------------------- combined controller


@dataclass(frozen=True)
class JointController:
    """One evolved joint: its survivors, genes and the readout that turns spikes into degrees."""

    joint: str
    survivors: tuple[str, ...]
    genes: np.ndarray
    range_deg: tuple[float, float]

    def summer(self) -> dict[str, float]:
        return {m: float(self.genes[motor_gene_indices(m)[2]]) for m in self.survivors}

    def filter_hz(self) -> tuple[float, float]:
        return float(self.genes[_gene("fc1_hz")]), float(self.genes[_gene("fc2_hz")])


def neuron_name(leg: str, joint: str, motor: str) -> str:
    return f"{leg}_{joint}_{motor}"


def joint_mapping(controllers: Sequence[JointController], legs: Sequence[str] = ("left",),
                  plain_names: bool = False) -> JointMapping:
    """The `cpg.readout.angles` joint mapping (summer weights, filter, range) of evolved joints.

    ``plain_names``: the neurons keep their Figure 54 names (a single-joint network);
    otherwise they are prefixed ``<leg>_<joint>_`` as in `combined_network`.
    """
    joints = []
    for leg in legs:
        for ctl in controllers:
            fc1, fc2 = ctl.filter_hz()
            terms = tuple((m if plain_names else neuron_name(leg, ctl.joint, m), w) for m, w in ctl.summer().items())
            joints.append(Joint(f"{leg}_{ctl.joint}", terms, ctl.range_deg[0], ctl.range_deg[1], FilterParams(fc1, fc2)))
    return JointMapping(tuple(joints))


def combined_network(hco: HalfCentre, controllers: Sequence[JointController], name: str = "human_combined") -> Network:
    """Hip and knee networks on one half-centre, for both legs.

    The left leg is each controller as evolved; the right leg's copies are inhibited by
    the other half-centre neuron (CPG1 <-> CPG2), which fires half a period later, so the
    right leg runs 180 deg behind. All motor neurons come after the half-centre, so in
    the thesis' update order each sees exactly the inputs it saw when it was evolved:
    the left leg's spikes are identical to the separate networks'.
    """
    neurons = [Neuron(nm, *hco.row()) for nm in HCO]
    links = [Connection("CPG1", "CPG2", hco.weight), Connection("CPG2", "CPG1", hco.weight)]
    for leg in LEGS:
        for ctl in controllers:
            for m in ctl.survivors:
                a_idx, w_idx, _ = motor_gene_indices(m)
                nm = neuron_name(leg, ctl.joint, m)
                neurons.append(Neuron(nm, *hco.row(a=float(ctl.genes[a_idx]))))
                source = INHIBITOR[m] if leg == "left" else OTHER_HCO[INHIBITOR[m]]
                links.append(Connection(source, nm, float(ctl.genes[w_idx])))
    return Network(neurons=tuple(neurons), connections=tuple(links), name=name)


def fitness_window_steps(period_s: float, h: float) -> tuple[int, int]:
    """The updates whose filtered signal set the fitness' scale: the second period, round(T/h) .. floor(2T/h)."""
    return int(round(period_s / h)), steps_for(2 * period_s, h)


def combined_controller(hco: HalfCentre, controllers: Sequence[JointController], limits: Limits,
                        servo_tick_s: float, warm_start_ticks: int | None, name: str = "human_combined",
                        provenance: Mapping | None = None) -> Controller:
    """The two-leg controller: `combined_network`, every joint scaled with the evolved (left) leg's gains.

    The gains are those the fitness set: the extremes of the left leg's filtered signal over
    the second period. The right leg is the same controller half a period later, so it uses
    the same gains: its own second-period window would catch a different part of the
    start-up transient and give it different gains (docs/human_controller.md, "Right leg").
    """
    net = combined_network(hco, controllers, name)
    mapping = joint_mapping(controllers, LEGS)
    reference = {f"{leg}_{c.joint}": f"left_{c.joint}" for leg in LEGS for c in controllers}
    return design_controller(net, mapping, limits, fitness_window_steps(1.0 / hco.frequency_hz, net.h),
                             warm_start_ticks, reference=reference, servo_tick_s=servo_tick_s, name=name,
                             provenance=provenance)


@dataclass(frozen=True)
class LegShift:
    """How well the right leg repeats the left one some steps later (`right_leg_shift`).

    Deviations are max |right(t + shift) - left(t)| in degrees, per joint.
    """

    shift_steps: int  # the best shift found
    half_period_steps: int  # round(T / 2 / h), the centre of the search
    oscillator_period_steps: int  # median interval of the half-centre neuron's burst onsets
    deviation_deg: dict[str, float]  # at the best shift, from t = T to the end
    half_period_deviation_deg: dict[str, float]  # at exactly T/2, from t = T to the end
    last_period_deviation_deg: dict[str, float]  # at the best shift, over about the run's last period


def right_leg_shift(
    angles: Mapping[str, np.ndarray],
    hco_spike_steps: np.ndarray,
    h: float,
    period_s: float,
    joints: Sequence[str] = JOINTS,
    *,
    duration_s: float | None = None,
    search_steps: int = 20,
    tail_steps: int = 25,
    burst_gap_fraction: float = 0.25,
    last_period_from_end: float = 1.5,
) -> LegShift:
    """Find the step shift by which the right leg follows the left one (combined controller).

    angles: ``left_<joint>`` and ``right_<joint>`` series (deg, one value per step h from
    t = 0) of a `combined_network` run, e.g. `combined_angles`; hco_spike_steps: the
    steps where the half-centre neuron driving the left leg (CPG1) spiked; period_s: T.

    The right leg runs half the oscillator's own period behind, which need not be T/2
    (the oscillator's period is not exactly T, and an odd number of steps halves into
    two different shifts), so the shift is searched over half ± ``search_steps`` steps,
    half = round(T / 2 / h): the one minimising the sum over ``joints`` of the maximum
    deviation from t = T (past the fitness' first period). Every comparison window
    stops ``tail_steps`` before the run's end minus ``half`` so the shifted right leg
    stays inside the run (tail_steps must be at least search_steps). The "last period"
    window starts ``last_period_from_end`` periods before the run's end (its length is
    then about one period), or at t = T if that is later. The oscillator's own period is
    the median interval between burst onsets: spikes after a silence longer than
    ``burst_gap_fraction`` T. ``duration_s`` is the simulated time (default: the series'
    (length - 1) h).
    """
    if tail_steps < search_steps:
        raise UserError(f"right_leg_shift: tail_steps ({tail_steps}) must be at least search_steps ({search_steps})")
    series = {f"{leg}_{j}": np.asarray(angles[f"{leg}_{j}"], dtype=np.float64) for j in joints for leg in LEGS}
    n = min(len(s) for s in series.values())
    if duration_s is None:
        duration_s = (n - 1) * h
    half = int(round(period_s / 2 / h))
    start = int(round(period_s / h))
    last = max(start, int(round((duration_s - last_period_from_end * period_s) / h)))
    if n - start - half - tail_steps < 1:
        raise UserError(f"right_leg_shift: {n} steps are too short for a period of {period_s:g} s")
    steps = np.asarray(hco_spike_steps, dtype=np.int64)
    onsets = steps[np.r_[True, np.diff(steps) > int(round(burst_gap_fraction * period_s / h))]] if steps.size else steps
    osc_steps = int(np.median(np.diff(onsets))) if onsets.size > 1 else 0

    def deviation(joint: str, shift: int, first: int = start) -> float:
        length = n - first - half - tail_steps
        right, left = series[f"right_{joint}"], series[f"left_{joint}"]
        return float(np.max(np.abs(right[first + shift:first + shift + length] - left[first:first + length])))

    best = min(range(half - search_steps, half + search_steps + 1), key=lambda k: sum(deviation(j, k) for j in joints))
    return LegShift(
        shift_steps=best, half_period_steps=half, oscillator_period_steps=osc_steps,
        deviation_deg={j: deviation(j, best) for j in joints},
        half_period_deviation_deg={j: deviation(j, half) for j in joints},
        last_period_deviation_deg={j: deviation(j, best, last) for j in joints},
    )


def joint_controller(hco: HalfCentre, ctl: JointController, limits: Limits, servo_tick_s: float,
                     warm_start_ticks: int | None, leg: str = "left", provenance: Mapping | None = None) -> Controller:
    """One joint's pruned network as a controller, scaled exactly as its fitness scaled it."""
    net = build_network(hco, ctl.genes, ctl.survivors, name=f"human_{ctl.joint}")
    mapping = joint_mapping([ctl], [leg], plain_names=True)
    return design_controller(net, mapping, limits, fitness_window_steps(1.0 / hco.frequency_hz, net.h),
                             warm_start_ticks, servo_tick_s=servo_tick_s, name=net.name, provenance=provenance)


__all__ = [
    "GENE_NAMES", "MOTOR_NEURONS", "INHIBITOR", "HalfCentre", "Target", "ControllerFitness", "Evaluation",
    "JointController", "PruneRound", "Protocol", "Stage", "JointRun", "evolve_joint", "protocol_from_config", "hco_from_config", "joint_rng", "run_record",
    "controller_from_record", "load_table07", "load_stage1_row", "load_initial_genes", "make_target",
    "samples_per_period", "population_arrays", "build_network", "mse",
    "optimise", "prune", "small_summer_weights", "drop_weakest", "summer_shares", "combined_network",
    "joint_controller", "joint_mapping", "combined_controller", "fitness_window_steps", "motor_gene_indices", "LegShift", "right_leg_shift",
]
