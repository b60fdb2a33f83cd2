"""The human-like controller's fitness (docs/model.md#human-like-controller) of one joint (batched): simulate two periods, sum, filter, scale, score.

Simulate 0 .. 2T (T = 1/f), scale the filtered signal by the extremes of its second period,
sample that period at the n instants of one human period and return the mean squared error
in deg^2 (the choices where the thesis is silent: docs/human_controller.md and the package
docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from cpg.errors import UserError
from cpg.model.network import DEFAULT_H
from cpg.readout.angles import summed_sample, summed_signals
from cpg.readout.filter import lowpass_members
from cpg.readout.scaling import apply_scale, calibrate, divisors
from cpg.search.objectives import gene_array
from cpg.sim.equations import TWO_PI, constant_alpha, rc_stages
from cpg.sim.kernel import SimResult, simulate_population, steps_for
from cpg.protocols.human.network import (
    GENE_NAMES, MOTOR_NEURONS, HalfCentre, _check_survivors, _gene, motor_gene_indices, population_arrays,
)
from cpg.protocols.human.targets import Target


def fitness_window_steps(period_s: float, h: float) -> tuple[int, int]:
    """The updates whose filtered signal set the fitness' scale: the second period, round(T/h) .. floor(2T/h)."""
    return int(round(period_s / h)), steps_for(2 * period_s, h)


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


@nb.njit(cache=True, error_model="numpy")
def _window_readout(raster, first, gains, h, fc1, fc2, ref_start, ref_stop, sample_steps):  # pragma: no cover - compiled
    """`evaluate`'s summer and filter in one pass, keeping only what the score reads.

    Returns the filtered signal at the sample steps (n, P: its transpose has the layout of
    ``y[:, steps]``, so numpy's mean adds the squared errors in `evaluate`'s order), its
    maximum and minimum over [ref_start, ref_stop), whether any summed sample is non-zero,
    and whether all are finite. The terms are added and filtered in `summed_signals`' and
    `lowpass_members`' order (A = B = 0: `rc_stages` with gain 1 and a constant alpha1), so
    the numbers are theirs bit for bit.
    """
    P, S, _ = raster.shape
    sampled = np.zeros((sample_steps.shape[0], P))
    top = np.empty(P)
    bottom = np.empty(P)
    spiking = np.zeros(P, dtype=np.bool_)
    finite = np.ones(P, dtype=np.bool_)
    y_row = np.empty(S)
    for p in range(P):
        alpha1 = constant_alpha(h, fc1[p], 1.0, TWO_PI)
        alpha2 = constant_alpha(h, fc2[p], 1.0, TWO_PI)
        x = 0.0
        y = 0.0
        for s in range(S):
            acc = summed_sample(raster, p, s, first, gains)
            if acc != 0.0:
                spiking[p] = True
                finite[p] &= math.isfinite(acc)
            x, y = rc_stages(acc, 1.0, alpha1, alpha2, x, y, 1.0)
            y_row[s] = y
        hi, lo = -math.inf, math.inf
        for s in range(ref_start, ref_stop):
            hi = max(hi, y_row[s])
            lo = min(lo, y_row[s])
        top[p] = hi
        bottom[p] = lo
        for j in range(sample_steps.shape[0]):
            sampled[j, p] = y_row[sample_steps[j]]
    return sampled, top, bottom, spiking, finite


@dataclass
class Evaluation:
    """Everything one fitness call computed, kept for figures and files."""

    mse: np.ndarray  # (P,) deg^2 (+inf for failed members)
    filtered: np.ndarray  # (P, S) filtered spike sum at every 2 ms step
    summed: np.ndarray  # (P, S) weighted spike sum before the filter
    sampled: np.ndarray  # (P, n) the angle at the target's instants
    result: SimResult
    scale: tuple  # (lo, hi, positive (P, 1), negative (P, 1)) of `apply_scale`

    @property
    def angle(self) -> np.ndarray:
        """(P, S) scaled joint angle at every 2 ms step (the GA only needs `sampled`: computed on demand)."""
        return apply_scale(self.filtered, *self.scale)


@dataclass(frozen=True)
class ControllerFitness:
    """The human-like controller's fitness (docs/model.md#human-like-controller) of one joint for networks with the given survivors (batched)."""

    hco: HalfCentre
    target: Target
    survivors: tuple[str, ...] = MOTOR_NEURONS
    h: float = DEFAULT_H
    window: Window = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "survivors", _check_survivors(self.survivors))
        object.__setattr__(self, "window", Window.for_target(self.target, self.h))

    def evaluate(self, genes, *, n_steps: int | None = None, traces: bool = False) -> Evaluation:
        """Simulate, sum, filter, scale (by the second period) and score a population."""
        win = self.window
        genes, result, A = self._simulate(genes, win.n_steps if n_steps is None else max(int(n_steps), win.n_steps), traces)
        summed = summed_signals(result.raster[:, :, 2:], A)
        failed = (result.diverged[:, 0] >= 0) | ~(summed != 0).any(axis=1)
        summed[failed] = 0.0
        y = lowpass_members(summed, self.h, genes[:, _gene("fc1_hz")], genes[:, _gene("fc2_hz")])
        score, sampled, scale = self._score(y[:, win.sample_steps], *calibrate(y[:, win.ref_start:win.ref_stop]), failed)
        return Evaluation(mse=score, filtered=y, summed=summed, sampled=sampled, result=result, scale=scale)

    def __call__(self, genes) -> np.ndarray:
        """`evaluate(genes).mse` without its (P, S) arrays: the GA's objective."""
        win = self.window
        genes, result, A = self._simulate(genes, win.n_steps, False)
        fc1, fc2 = (np.ascontiguousarray(genes[:, _gene(g)]) for g in ("fc1_hz", "fc2_hz"))
        raw, top, bottom, spiking, finite = _window_readout(result.raster, 2, A, self.h, fc1, fc2, win.ref_start,
                                                            win.ref_stop, win.sample_steps)
        failed = (result.diverged[:, 0] >= 0) | ~spiking
        if not finite[~failed].all():
            raise UserError("filter: the signal contains NaN or infinite samples")
        return self._score(raw.T, *divisors(top, bottom), failed)[0]

    def _simulate(self, genes, n_steps: int, traces: bool):
        """(checked genes, the population's run, summer gains (P, survivors))."""
        genes = gene_array(genes, GENE_NAMES, "genes", UserError)
        params, weights = population_arrays(self.hco, genes, self.survivors)
        result = simulate_population(params, weights, n_steps, h=self.h, traces=traces)
        return genes, result, np.ascontiguousarray(genes[:, [motor_gene_indices(m)[2] for m in self.survivors]])

    def _score(self, at_samples, positive, negative, failed):
        """(MSE with +inf for failed members, the scaled samples, the scale) from the filtered signal at the samples."""
        lo, hi = self.target.range_deg
        scale = (lo, hi, positive[:, None], negative[:, None])
        sampled = apply_scale(at_samples, *scale)
        score = mse(self.target.angle_deg, sampled)
        score[failed | ~np.isfinite(score)] = np.inf
        return score, sampled, scale
