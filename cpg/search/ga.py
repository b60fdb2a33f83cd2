"""FBGAMIN-style adaptive-mutation breeder GA (thesis 4.3.2 and 15.1, docs/model.md#parameter-search).

A single-objective minimiser that knows nothing about neurons: a `Problem` is a
batched objective ``f(population (P, G)) -> fitness (P,)`` plus optional per-gene
bounds; `BreederGA` holds the algorithm's settings, a `Termination` says when to stop, and
`BreederGA.minimise(problem, trial, rng, termination)` runs it (a `Search` bundles the two).
docs/ga.md explains the design choices; in short:

- Genes are searched as sign * exp(y): the sign of every gene is the trial solution's
  (the thesis' initialisation trial * U(0, 5) keeps signs) and selection, recombination
  and mutation act on the log-magnitude y, because the parameters span ~10^-2 .. 10^9
  and a step must mean "a factor", not "an amount". A gene that is 0 in the trial stays 0.
- Generation 1 is the seeded population: member 0 = the trial, the others = trial times
  independent U(0, init_spread) per gene. Every later generation keeps the best member
  unchanged (elitism: best fitness never worsens) and fills the rest with children of
  two parents drawn from the best ``truncation`` fraction: extended intermediate
  recombination in y, then log-normal mutation of strength sigma. Two optional
  settings (off by default, so an unchanged settings object breeds the same bits):
  ``elite_children``, a fraction of the children that mutate the elite alone (a local
  polish), and ``sigma_spread``, which gives every child its own mutation scale,
  log-uniform in [sigma / spread, sigma * spread], because in a run of 2-5 generations
  the feedback rule has no time to find the scale a target needs.
- Feedback (the "adaptive mutation"): the success rate is the fraction of children
  that beat the better of their two parents; sigma grows by ``adapt_factor`` when it is
  above ``target_success`` and shrinks otherwise (Rechenberg's 1/5 rule applied to a
  population), clipped to [sigma_min, sigma_max].
- Stop (`Termination`) when the best fitness is below ``threshold`` or after
  ``max_generations`` generations (generation = one batched objective call).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from cpg.errors import UserError

Objective = Callable[[np.ndarray], np.ndarray]

HISTORY_FIELDS = (
    "generation", "evaluations", "best_fitness", "median_fitness", "success_rate", "mutation_sigma",
)


@dataclass(frozen=True)
class Problem:
    """What to minimise: a batched objective over G named genes, optionally bounded.

    ``lower``/``upper``: per-gene bounds on the gene value (None = unbounded). A bound
    on the wrong side of zero for a gene's sign is an error, since signs never change.
    """

    objective: Objective
    gene_names: tuple[str, ...]
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    def __post_init__(self):
        names = tuple(self.gene_names)
        if not names:
            raise UserError("a problem needs at least one gene")
        object.__setattr__(self, "gene_names", names)
        for side in ("lower", "upper"):
            value = getattr(self, side)
            if value is None:
                continue
            arr = np.asarray(value, dtype=np.float64).reshape(-1)
            if arr.shape != (len(names),):
                raise UserError(f"{side} bounds have {arr.size} values for {len(names)} genes {names}")
            if np.isnan(arr).any():
                raise UserError(f"{side} bound of gene {names[int(np.flatnonzero(np.isnan(arr))[0])]!r} is NaN")
            object.__setattr__(self, side, arr)
        if self.lower is not None and self.upper is not None and (self.lower > self.upper).any():
            k = int(np.flatnonzero(self.lower > self.upper)[0])
            raise UserError(f"gene {names[k]!r}: lower bound {float(self.lower[k])!r} > upper bound {float(self.upper[k])!r}")

    @property
    def n_genes(self) -> int:
        return len(self.gene_names)


@dataclass
class GAResult:
    """Outcome of one run. ``history`` has one row per generation (see HISTORY_FIELDS)."""

    best_genes: np.ndarray
    best_fitness: float
    generations: int
    converged: bool
    evaluations: int
    history: dict[str, np.ndarray] = field(repr=False)


@dataclass(frozen=True)
class Termination:
    """When a run stops: the best fitness below ``threshold`` (converged) or ``max_generations`` done.

    Generation 1 is the seeded initial population, so ``max_generations = 1`` evaluates it
    and stops. ``threshold = -inf`` runs the full budget.
    """

    threshold: float
    max_generations: int

    def __post_init__(self):
        if not (isinstance(self.max_generations, (int, np.integer)) and not isinstance(self.max_generations, bool)
                and self.max_generations >= 1):
            raise UserError(f"GA setting max_generations must be an integer >= 1, got {self.max_generations!r}")
        if not (_real(self.threshold) and not np.isnan(self.threshold)):
            raise UserError(f"GA setting threshold must be a number (stop once the best fitness is below it), "
                            f"got {self.threshold!r}")

    def converged(self, best: float) -> bool:
        return bool(best < self.threshold)

    def reached(self, generation: int, best: float) -> bool:
        return self.converged(best) or generation >= self.max_generations


@dataclass(frozen=True)
class Search:
    """An algorithm with its stop rule (pymoo's minimize(problem, algorithm, termination, seed))."""

    algorithm: "BreederGA"
    termination: Termination

    def minimise(self, problem: Problem, trial: Sequence[float], rng: np.random.Generator | int) -> GAResult:
        return self.algorithm.minimise(problem, trial, rng, self.termination)


#: The thesis' GA population, the default of `BreederGA.population` (its one home).
THESIS_POPULATION = 200


@dataclass(frozen=True)
class BreederGA:
    """Settings of the breeder GA (defaults: the thesis' population and spread, our breeder)."""

    population: int = THESIS_POPULATION
    init_spread: float = 5.0
    truncation: float = 0.1
    recombination_extension: float = 0.25
    sigma_initial: float = 0.1
    sigma_min: float = 1e-3
    sigma_max: float = 2.0
    adapt_factor: float = 1.5
    target_success: float = 0.2
    sigma_spread: float = 1.0
    elite_children: float = 0.0

    def __post_init__(self):
        def need(ok: bool, what: str, value) -> None:
            if not ok:
                raise UserError(f"GA setting {what} must be {_RULES[what]}, got {value!r}")

        need(isinstance(self.population, (int, np.integer)) and not isinstance(self.population, bool)
             and self.population >= 3, "population", self.population)
        need(_real(self.init_spread) and 0 < self.init_spread < np.inf, "init_spread", self.init_spread)
        need(_real(self.truncation) and 0 < self.truncation <= 1
             and round(self.truncation * self.population) >= 2, "truncation", self.truncation)
        need(_real(self.recombination_extension) and 0 <= self.recombination_extension < np.inf,
             "recombination_extension", self.recombination_extension)
        for name in ("sigma_initial", "sigma_min", "sigma_max"):
            need(_real(getattr(self, name)) and 0 < getattr(self, name) < np.inf, name, getattr(self, name))
        need(self.sigma_min <= self.sigma_initial <= self.sigma_max, "sigma_initial", self.sigma_initial)
        need(_real(self.adapt_factor) and 1 <= self.adapt_factor < np.inf, "adapt_factor", self.adapt_factor)
        need(_real(self.target_success) and 0 < self.target_success < 1, "target_success", self.target_success)
        need(_real(self.sigma_spread) and 1 <= self.sigma_spread < np.inf, "sigma_spread", self.sigma_spread)
        need(_real(self.elite_children) and 0 <= self.elite_children < 1, "elite_children", self.elite_children)

    @property
    def n_parents(self) -> int:
        return int(round(self.truncation * self.population))

    @property
    def n_elite_children(self) -> int:
        return int(round(self.elite_children * (self.population - 1)))

    def minimise(
        self, problem: Problem, trial: Sequence[float], rng: np.random.Generator | int, termination: "Termination"
    ) -> GAResult:
        """Minimise ``problem`` from ``trial`` until ``termination``; ``rng`` is a Generator or a seed."""
        rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(_seed(rng))
        trial = np.asarray(trial, dtype=np.float64).reshape(-1)
        names = problem.gene_names
        if trial.shape != (problem.n_genes,):
            raise UserError(f"trial solution has {trial.size} genes, the problem has {problem.n_genes} {names}")
        if not np.isfinite(trial).all():
            raise UserError(f"trial gene {names[int(np.flatnonzero(~np.isfinite(trial))[0])]!r} is not finite")
        sign = np.sign(trial)
        live = sign != 0
        y_lo, y_hi = _log_bounds(problem, trial, sign)
        lower = -np.inf if problem.lower is None else problem.lower
        upper = np.inf if problem.upper is None else problem.upper

        def genes(y: np.ndarray) -> np.ndarray:  # the value clip catches exp(log(bound)) rounding outwards
            return np.clip(sign * np.exp(y), lower, upper)

        P, G = self.population, problem.n_genes
        y = np.zeros((P, G))
        y[0, live] = np.log(np.abs(trial[live]))
        factors = rng.uniform(0.0, self.init_spread, size=(P - 1, G))
        y[1:, live] = y[0, live] + np.log(np.maximum(factors[:, live], np.finfo(float).tiny))
        y = np.clip(y, y_lo, y_hi)
        x = genes(y)
        x[0] = trial  # exactly: exp(log(x)) may differ from x in the last bit
        fitness = self._evaluate(problem, x)
        evaluations = P
        history = {name: [] for name in HISTORY_FIELDS}
        sigma = self.sigma_initial
        self._log(history, 1, evaluations, fitness, np.nan, np.nan)

        generation = 1
        while not termination.reached(generation, float(fitness.min())):
            order = np.argsort(fitness, kind="stable")
            parents = order[: self.n_parents]
            first = rng.integers(0, len(parents), size=P - 1)
            second = (first + rng.integers(1, len(parents), size=P - 1)) % len(parents)  # never the same parent
            pairs = parents[np.stack([first, second], axis=1)]
            pairs[: self.n_elite_children] = order[0]  # these children mutate the elite alone
            alpha = rng.uniform(-self.recombination_extension, 1 + self.recombination_extension, size=(P - 1, G))
            ya, yb = y[pairs[:, 0]], y[pairs[:, 1]]
            step = sigma * rng.standard_normal((P - 1, G))
            if self.sigma_spread > 1:  # each child its own scale, log-uniform in [sigma / spread, sigma * spread]
                step *= self.sigma_spread ** rng.uniform(-1.0, 1.0, size=(P - 1, 1))
            children = ya + alpha * (yb - ya) + step
            children[:, ~live] = 0.0
            children = np.clip(children, y_lo, y_hi)
            child_genes = genes(children)
            child_fitness = self._evaluate(problem, child_genes)
            evaluations += P - 1
            better_parent = np.minimum(fitness[pairs[:, 0]], fitness[pairs[:, 1]])
            success = float(np.mean(child_fitness < better_parent))
            bred_with = sigma
            sigma *= self.adapt_factor if success > self.target_success else 1 / self.adapt_factor
            sigma = min(max(sigma, self.sigma_min), self.sigma_max)
            elite = order[0]
            y = np.concatenate([y[elite : elite + 1], children])
            x = np.concatenate([x[elite : elite + 1], child_genes])
            fitness = np.concatenate([fitness[elite : elite + 1], child_fitness])
            generation += 1
            self._log(history, generation, evaluations, fitness, success, bred_with)

        best = int(np.argmin(fitness))
        return GAResult(
            best_genes=x[best].copy(),
            best_fitness=float(fitness[best]),
            generations=generation,
            converged=termination.converged(float(fitness[best])),
            evaluations=evaluations,
            history={k: np.asarray(v, dtype=np.int64 if k in ("generation", "evaluations") else np.float64)
                     for k, v in history.items()},
        )

    @staticmethod
    def _evaluate(problem: Problem, population: np.ndarray) -> np.ndarray:
        fitness = np.asarray(problem.objective(population), dtype=np.float64)
        if fitness.shape != (population.shape[0],):
            raise UserError(f"objective returned shape {fitness.shape} for a population of {population.shape[0]}")
        if np.isnan(fitness).any():
            k = int(np.flatnonzero(np.isnan(fitness))[0])
            raise UserError(f"objective returned NaN for member {k} (genes {population[k].tolist()}); "
                            f"return +inf for failed members")
        return fitness

    @staticmethod
    def _log(history, generation, evaluations, fitness, success, sigma) -> None:
        row = (generation, evaluations, float(fitness.min()), float(np.median(fitness)), success, sigma)
        for name, value in zip(HISTORY_FIELDS, row):
            history[name].append(value)


_RULES = {
    "population": "an integer >= 3",
    "init_spread": "a positive finite number",
    "truncation": "in (0, 1] and select at least 2 parents",
    "recombination_extension": "a finite number >= 0",
    "sigma_initial": "positive, finite and within [sigma_min, sigma_max]",
    "sigma_min": "positive and finite",
    "sigma_max": "positive and finite",
    "adapt_factor": "a finite number >= 1",
    "target_success": "in (0, 1)",
    "sigma_spread": "a finite number >= 1 (1 = every child uses sigma itself)",
    "elite_children": "in [0, 1) (fraction of children that mutate the elite without recombination)",
}


#: The settings a config's ``ga`` mapping may give: every field of `BreederGA`.
GA_SETTINGS = tuple(f.name for f in fields(BreederGA))


def search_from_settings(settings: Mapping[str, Any] | None, threshold: float, max_generations: int,
                         where: str = "ga") -> Search:
    """The one way to build a GA from config: `BreederGA(**settings)` (unknown keys refused by name) and its stop rule."""
    settings = dict(settings or {})
    unknown = sorted(set(settings) - set(GA_SETTINGS), key=str)
    if unknown:
        raise UserError(f"{where}: unknown setting(s) {', '.join(map(str, unknown))}; allowed: {', '.join(GA_SETTINGS)}")
    return Search(BreederGA(**settings), Termination(threshold, max_generations))


def _real(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _seed(value) -> int:
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 0):
        raise UserError(f"seed must be a non-negative integer or a numpy Generator, got {value!r}")
    return int(value)


def _log_bounds(problem: Problem, trial: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on log|gene| implied by the value bounds and each gene's (fixed) sign."""
    G = problem.n_genes
    lower = np.full(G, -np.inf) if problem.lower is None else problem.lower
    upper = np.full(G, np.inf) if problem.upper is None else problem.upper
    for k, name in enumerate(problem.gene_names):
        if not lower[k] <= trial[k] <= upper[k]:
            raise UserError(f"trial gene {name!r} = {float(trial[k])!r} is outside its bounds "
                            f"[{float(lower[k])!r}, {float(upper[k])!r}]")
    # magnitude bounds: for a positive gene |x| in [max(lo, 0), hi]; for a negative one in [max(-hi, 0), -lo]
    mag_lo = np.where(sign > 0, np.maximum(lower, 0.0), np.maximum(-upper, 0.0))
    mag_hi = np.where(sign > 0, upper, -lower)
    with np.errstate(divide="ignore"):
        y_lo = np.where(sign != 0, np.log(mag_lo), -np.inf)
        y_hi = np.where(sign != 0, np.log(mag_hi), np.inf)
    return y_lo, y_hi
