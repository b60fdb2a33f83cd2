"""The breeder GA on functions whose minimum is known, and its contract."""

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.search.ga import BreederGA, Search, Termination, Problem

TARGET = np.array([2.0, -3.0, 0.5, 70.0])


def shifted_sphere(X):
    return (((X - TARGET) / TARGET) ** 2).sum(axis=1)


def rosenbrock(X):
    return ((1 - X[:, :-1]) ** 2 + 100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2).sum(axis=1)


def rastrigin(X):
    Z = np.log(np.abs(X))
    return 10 * X.shape[1] + (Z**2 - 10 * np.cos(2 * np.pi * Z)).sum(axis=1)


class Recorder:
    """An objective wrapper keeping every population it was asked to score."""

    def __init__(self, f):
        self.f, self.calls = f, []

    def __call__(self, X):
        self.calls.append(X.copy())
        return self.f(X)


def test_converges_on_shifted_sphere_to_the_known_minimum():
    ga = Search(BreederGA(), Termination(1e-6, 300))
    r = ga.minimise(Problem(shifted_sphere, tuple("abcd")), [1.0, -1.0, 1.0, 1.0], 3)
    assert r.converged and r.best_fitness < 1e-6 and r.generations < 300
    np.testing.assert_allclose(r.best_genes, TARGET, rtol=2e-3)  # fitness < 1e-6: each gene within 0.1 %


def test_converges_on_rosenbrock_valley():
    # slow for a breeder GA (docs/ga.md): a loose threshold, but the minimum must be found
    ga = Search(BreederGA(), Termination(1e-4, 300))
    r = ga.minimise(Problem(rosenbrock, ("x", "y")), [0.3, 0.3], 0)
    assert r.converged
    np.testing.assert_allclose(r.best_genes, [1.0, 1.0], atol=2e-2)


def test_elitism_best_never_worsens_and_elite_is_kept():
    obj = Recorder(rastrigin)
    r = Search(BreederGA(), Termination(-np.inf, 25)).minimise(Problem(obj, tuple("abcde")), [3.0] * 5, 0)
    best = r.history["best_fitness"]
    assert r.generations == 25 and len(best) == 25
    assert (np.diff(best) <= 0).all()
    assert best[-1] < best[0]  # it did make progress, so the check above had something to check
    # the elite is never re-evaluated: each generation's best is the min over everything seen so far
    seen = np.minimum.accumulate([rastrigin(X).min() for X in obj.calls])
    np.testing.assert_array_equal(best, seen)
    assert r.best_fitness == best[-1] and rastrigin(r.best_genes[None])[0] == r.best_fitness


def test_same_seed_same_bits_different_seed_different_result():
    def run(seed):
        return Search(BreederGA(), Termination(-np.inf, 8)).minimise(
            Problem(rastrigin, tuple("abc")), [2.0, -4.0, 0.1], seed)

    a, b, c = run(11), run(11), run(12)
    assert a.best_genes.tobytes() == b.best_genes.tobytes()
    for k in a.history:
        assert a.history[k].tobytes() == b.history[k].tobytes()
    assert a.best_genes.tobytes() != c.best_genes.tobytes()
    # a Generator passed in is used as is (one explicit stream)
    d = Search(BreederGA(), Termination(-np.inf, 8)).minimise(
        Problem(rastrigin, tuple("abc")), [2.0, -4.0, 0.1], np.random.default_rng(11))
    assert d.best_genes.tobytes() == a.best_genes.tobytes()


def test_initial_population_is_trial_times_uniform_0_5_with_signs_kept():
    obj = Recorder(shifted_sphere)
    trial = np.array([2.0, -3.0, 0.0, 7.0])
    Search(BreederGA(), Termination(-np.inf, 3)).minimise(Problem(obj, tuple("abcd")), trial, 5)
    first = obj.calls[0]
    assert first.shape == (200, 4)
    np.testing.assert_array_equal(first[0], trial)
    ratio = first[1:, [0, 1, 3]] / trial[[0, 1, 3]]
    assert (ratio >= 0).all() and (ratio < 5).all()
    assert abs(ratio.mean() - 2.5) < 0.15 and abs(ratio.var() - 25 / 12) < 0.3  # U(0, 5)
    assert (first[:, 2] == 0).all()  # a zero gene stays zero
    # later generations score only the 199 children (the elite's fitness is known), once per generation
    assert [c.shape[0] for c in obj.calls] == [200, 199, 199]
    assert all((np.sign(c) == np.sign(trial)).all() for c in obj.calls)


def test_stops_at_threshold_after_first_generation_if_trial_meets_it():
    obj = Recorder(shifted_sphere)
    r = Search(BreederGA(), Termination(1e-3, 10)).minimise(Problem(obj, tuple("abcd")), TARGET, 0)
    assert r.converged and r.generations == 1 and len(obj.calls) == 1 and r.evaluations == 200
    np.testing.assert_array_equal(r.best_genes, TARGET)


def test_feedback_rule_grows_sigma_on_success_and_shrinks_it_on_failure():
    calls = {"n": 0}

    def improving(X):  # every new generation beats every parent: success rate 1
        calls["n"] += 1
        return np.full(X.shape[0], 100.0 - calls["n"])

    def worsening(X):
        calls["n"] += 1
        return np.full(X.shape[0], float(calls["n"]))

    ga = Search(BreederGA(sigma_initial=0.1, adapt_factor=2.0, sigma_max=1.0, sigma_min=0.01), Termination(-np.inf, 6))
    up = ga.minimise(Problem(improving, ("a",)), [1.0], 0).history
    np.testing.assert_allclose(up["mutation_sigma"][1:], [0.1, 0.2, 0.4, 0.8, 1.0])
    np.testing.assert_array_equal(up["success_rate"][1:], 1.0)
    calls["n"] = 0
    down = ga.minimise(Problem(worsening, ("a",)), [1.0], 0).history
    np.testing.assert_allclose(down["mutation_sigma"][1:], [0.1, 0.05, 0.025, 0.0125, 0.01])
    assert np.isnan(down["mutation_sigma"][0]) and np.isnan(down["success_rate"][0])
    np.testing.assert_array_equal(down["evaluations"], [200, 399, 598, 797, 996, 1195])


def _second_generation_steps(**settings):
    """log|child| - log|elite| per child and gene of generation 2."""
    obj = Recorder(rastrigin)
    genes = 40
    Search(BreederGA(**settings), Termination(-np.inf, 2)).minimise(
        Problem(obj, tuple(f"g{k}" for k in range(genes))), np.full(genes, 3.0), 4)
    first, second = obj.calls
    elite = first[np.argmin(rastrigin(first))]
    return np.log(np.abs(second)) - np.log(np.abs(elite))


def test_elite_children_are_mutants_of_the_elite_alone():
    # 0.3 of 199 children = 60 mutate the elite; a recombined child lies ~ log(5) away from it
    steps = _second_generation_steps(elite_children=0.3, sigma_initial=0.01)
    rms = np.sqrt((steps**2).mean(axis=1))
    np.testing.assert_allclose(rms[:60], 0.01, rtol=0.3)  # 40 genes: the RMS estimates sigma to ~11 %
    assert (rms[60:] > 0.1).all()


def test_sigma_spread_gives_each_child_a_log_uniform_scale():
    sigma, spread = 0.02, 10.0
    steps = _second_generation_steps(elite_children=0.99, sigma_initial=sigma, sigma_spread=spread)
    rms = np.sqrt((steps[:197] ** 2).mean(axis=1))  # per-child scale (40 genes: ~11 % noise)
    assert rms.min() > 0.6 * sigma / spread and rms.max() < 1.4 * sigma * spread
    # log-uniform: the scales' logs fill [-log spread, +log spread] around log sigma evenly
    z = np.log(rms / sigma) / np.log(spread)
    assert z.min() < -0.8 and z.max() > 0.8 and abs(np.median(z)) < 0.2
    fixed = _second_generation_steps(elite_children=0.99, sigma_initial=sigma)  # spread 1: one scale
    fixed_rms = np.sqrt((fixed[:197] ** 2).mean(axis=1))
    assert fixed_rms.max() / fixed_rms.min() < 2


def test_bounds_are_respected_by_every_evaluated_member():
    obj = Recorder(shifted_sphere)
    lower = np.array([1.0, -4.0, 0.4, 1.0])
    upper = np.array([2.5, -0.5, 3.0, 50.0])  # the optimum's 70 is outside: it must push against 50
    r = Search(BreederGA(), Termination(-np.inf, 15)).minimise(
        Problem(obj, tuple("abcd"), lower, upper), [1.5, -1.0, 1.0, 10.0], 2)
    allX = np.concatenate(obj.calls)
    assert (allX >= lower).all() and (allX <= upper).all()
    assert r.best_genes[3] == pytest.approx(50.0, rel=1e-3)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(population=2), "population"),
        (dict(max_generations=0), "max_generations"),
        (dict(truncation=0.001), "truncation"),
        (dict(sigma_initial=5.0), "sigma_initial"),
        (dict(adapt_factor=0.5), "adapt_factor"),
        (dict(threshold=float("nan")), "threshold"),
        (dict(init_spread=-1.0), "init_spread"),
        (dict(sigma_spread=0.5), "sigma_spread"),
        (dict(elite_children=1.0), "elite_children"),
    ],
)
def test_bad_settings_are_named(kwargs, message):
    stop = {k: kwargs.pop(k) for k in ("threshold", "max_generations") if k in kwargs}
    with pytest.raises(UserError, match=message):
        Termination(**({"threshold": 1.0, "max_generations": 5} | stop))
        BreederGA(**kwargs)


def test_bad_problem_and_trial_errors_are_clear():
    ga = Search(BreederGA(), Termination(1.0, 2))
    with pytest.raises(UserError, match="3 genes, the problem has 4"):
        ga.minimise(Problem(shifted_sphere, tuple("abcd")), [1, 2, 3], 0)
    with pytest.raises(UserError, match="'b' is not finite"):
        ga.minimise(Problem(shifted_sphere, tuple("abcd")), [1, np.inf, 3, 4], 0)
    with pytest.raises(UserError, match="'a' = 5.0 is outside its bounds"):
        ga.minimise(Problem(shifted_sphere, tuple("abcd"), [0] * 4, [1, 1, 1, 1]), [5.0, 1, 1, 1], 0)
    with pytest.raises(UserError, match="gene 'b': lower bound"):
        Problem(shifted_sphere, ("a", "b"), [0, 2], [1, 1])
    with pytest.raises(UserError, match="NaN for member"):
        ga.minimise(Problem(lambda X: np.full(len(X), np.nan), ("a",)), [1.0], 0)
    with pytest.raises(UserError, match="returned shape"):
        ga.minimise(Problem(lambda X: np.zeros(3), ("a",)), [1.0], 0)
    with pytest.raises(UserError, match="seed"):
        ga.minimise(Problem(shifted_sphere, tuple("abcd")), TARGET, -1)
