"""Evolving one joint: the GA over the live genes, pruning (Figure 55) and our refinement."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.search.ga import GAResult, Problem, Search, search_from_settings
from cpg.search.objectives import gene_array
from cpg.protocols.human.network import (
    FILTER_GENES, GENE_NAMES, JOINTS, MOTOR_NEURONS, HalfCentre, _check_survivors, _gene, motor_gene_indices,
)
from cpg.protocols.human.fitness import ControllerFitness
from cpg.protocols.human.targets import Target


@dataclass
class Optimised:
    genes: np.ndarray  # (20,)
    mse: float
    ga: GAResult


def gene_bounds(h: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) per gene of `GENE_NAMES`: the region where every member is a buildable controller.

    The filter's cut-offs must lie in (0, Nyquist) of the network's step (`JointMapping.check_against`
    refuses fc >= 1/(2h), `FilterParams` fc <= 0): bounded to [smallest positive float, the float just
    below 1/(2h)]; the GA clips its members into them (a repair). Every other gene is valid at any
    finite value of its (fixed) sign: tonic inputs and summer weights of either sign, inhibitions
    negative (the GA never changes a sign).
    """
    lower = np.full(len(GENE_NAMES), -np.inf)
    upper = np.full(len(GENE_NAMES), np.inf)
    for g in FILTER_GENES:
        lower[_gene(g)] = np.finfo(float).tiny
        upper[_gene(g)] = np.nextafter(1.0 / (2.0 * h), 0.0)
    return lower, upper


def optimise(fitness: ControllerFitness, start: np.ndarray, ga: Search, rng: np.random.Generator) -> Optimised:
    """Run the GA over the live genes (a, I, A of the survivors; fc1, fc2) from `start`, inside `gene_bounds`.

    Genes of pruned neurons are held fixed; the GA's elitism keeps the start's fitness
    as an upper bound, since the start is member 0 of generation 1. Every member is a
    buildable controller (the bounds), so the best one is too.
    """
    start = gene_array(start, GENE_NAMES, "start genes", UserError)[0]
    live = [i for m in fitness.survivors for i in motor_gene_indices(m)] + [_gene(g) for g in FILTER_GENES]
    live = sorted(live)

    def objective(sub: np.ndarray) -> np.ndarray:
        full = np.repeat(start[None], sub.shape[0], axis=0)
        full[:, live] = sub
        return fitness(full)

    lower, upper = gene_bounds(fitness.h)
    problem = Problem(objective=objective, gene_names=tuple(GENE_NAMES[i] for i in live), lower=lower[live],
                      upper=upper[live])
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
    """The human-like controller (docs/model.md#human-like-controller) for one joint: evolve the full network, prune (Figure 55), then refine.

    Refinement (beyond the thesis): while more than ``max_neurons`` survive, remove the
    neuron with the smallest summer share; at every size run the GA ``refine_restarts``
    times in a row (each restart re-spreads a population around the best so far) for at
    most ``refine_generations`` generations, stopping below ``refine_threshold``, with the
    GA settings ``ga`` updated by ``refine_ga`` (the thesis protocol uses ``ga`` alone).
    """
    history: list[dict] = []
    thesis_ga = search_from_settings(protocol.ga, protocol.threshold, protocol.max_generations, "human.ga")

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
        refine_ga = search_from_settings({**protocol.ga, **protocol.refine_ga}, protocol.refine_threshold,
                                         protocol.refine_generations, "human.refine.ga")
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


def joint_rng(seed: int, joint: str) -> np.random.Generator:
    """One generator per (seed, joint): hip and knee runs are independent and reproducible."""
    return np.random.default_rng([int(seed), JOINTS.index(joint)])
