"""Stage 2's report section (PHASES, thesis 15.1.2 against this project's sweeps): the rows of the
thesis-vs-ours table and the section's text; the workflow script draws the figures (a layer above)
and puts the parts in order.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import pandas as pd

from cpg import reporting as rp
from cpg.protocols.sweeps import best_phase_fitness

#: the thesis' generations per stage-2 target (15.1.2, Figures 63, 64, 69, 70): at most 4, about 2 on average
THESIS_MAX_GENERATIONS, THESIS_MEAN_GENERATIONS = 4, 2
#: this project's goal for stages 1 and 2 of the thesis grid on 2 cores (s)
GRID_TIME_TARGET_S = 120.0


def best_possible(df: pd.DataFrame, h: float) -> np.ndarray:
    """Per row, the lowest fitness whole steps of h allow at its (frequency, phase) target."""
    return np.array([best_phase_fitness(f, p, h) for f, p in zip(df["frequency_hz"], df["phase_deg"])])


def introduction(threshold: float, max_generations: int, h: float) -> str:
    return rp.paragraph(
        "PHASES (docs/ga.md): CPG3's six parameters and I23 are evolved for each (frequency, phase) target with CPG1/CPG2 "
        "fixed at this project's stage-1 oscillator; the first target starts from that frequency's oscillator genes, "
        f"every later one from the previous best. Stop at fitness < {threshold:g} deg^2 or after {max_generations} "
        f"generations. Event times are whole {h * 1000:g} ms steps, so the phase moves in steps of 360 f h degrees: a target "
        "whose nearest reachable phase is more than 1 deg away cannot meet the threshold (the 'best possible' column).")


class GridTally:
    """Generations of the feasible thesis-grid targets and the names of the infeasible ones, over sweeps."""

    def __init__(self) -> None:
        self.generations: list[int] = []
        self.infeasible: list[str] = []


def sweep_row(name: str, df: pd.DataFrame, spec: Mapping, threshold: float, h: float, grid: GridTally) -> dict:
    """One sweep's "targets met" row; its thesis-grid targets are added to `grid`."""
    met = int((df["fitness_deg2"] < threshold).sum())
    limit = best_possible(df, h)
    feasible = limit < threshold
    at_limit = int(np.isclose(df["fitness_deg2"], limit, rtol=1e-9, atol=1e-12)[~feasible].sum())
    if spec["thesis_grid"]:
        grid.generations += df["generations"][feasible].tolist()
        grid.infeasible += [f"{name} {f:g} Hz/{p:g} deg" for f, p in zip(df["frequency_hz"][~feasible], df["phase_deg"][~feasible])]
    return dict(quantity=f"{name}: targets met (< {threshold:g} deg^2)", thesis="all" if spec["thesis_grid"] else "–",
                ours=f"{met}/{len(df)}" + (f" (+{at_limit} at the best possible)" if at_limit else ""),
                match="yes" if met + at_limit == len(df) and met >= feasible.sum() else "no",
                note=f"max {int(df['generations'].max())}, mean {df['generations'].mean():.2f} generations; "
                     f"I23 x {spec['i23_scale']:g}")


def grid_rows(grid: GridTally, h: float, t13: pd.DataFrame, replay13: pd.DataFrame, t14: pd.DataFrame,
              replay14: pd.DataFrame) -> list[dict]:
    """Generations on the thesis grid against the thesis', and the replays of its tables 13 and 14."""
    gens = grid.generations
    return [
        dict(quantity="max generations per feasible thesis-grid target", thesis=THESIS_MAX_GENERATIONS,
             ours=int(max(gens)), match="yes" if max(gens) <= THESIS_MAX_GENERATIONS else "no", better="lower",
             note=f"infeasible at h = {h * 1000:g} ms (run to max generations): " + (", ".join(grid.infeasible) or "none")),
        dict(quantity="mean generations per feasible thesis-grid target", thesis=THESIS_MEAN_GENERATIONS,
             ours=round(float(np.mean(gens)), 2),
             match="yes" if np.mean(gens) <= THESIS_MEAN_GENERATIONS else "no", better="lower"),
        dict(quantity="table13 rows reproducing on the table12 oscillators", thesis=f"{len(t13)}/{len(t13)}",
             ours=f"{(replay13['reproduces'] == 'yes').sum()}/{len(t13)}"),
        dict(quantity="table14 rows reproducing (I23 x 1000)", thesis=f"{len(t14)}/{len(t14)}",
             ours=f"{(replay14['reproduces'] == 'yes').sum()}/{len(t14)}"),
    ]


def grid_time_row(stage1_seconds: float, sweep_seconds: Mapping[str, float], sweeps: Mapping[str, Mapping]) -> dict:
    """Wall time of the thesis grid: the stage-1 sweep job and the thesis-grid stage-2 sweep jobs, summed."""
    grid_sweeps = [name for name in sweep_seconds if sweeps[name]["thesis_grid"]]
    seconds = stage1_seconds + sum(sweep_seconds[name] for name in grid_sweeps)
    return dict(quantity="wall time of the thesis grid, stages 1 and 2 (s)", thesis="–", ours=round(seconds, 1),
                match="yes" if seconds < GRID_TIME_TARGET_S else "no",
                note=f"sum of the stage-1 sweep job and {len(grid_sweeps)} stage-2 sweep jobs run one after another "
                     f"(an upper bound for 2 cores); goal < {GRID_TIME_TARGET_S:g} s")


def target_labels(df: pd.DataFrame) -> list[str]:
    return [f"{s}:{f:g}Hz/{p:g}" for s, f, p in zip(df["sweep"], df["frequency_hz"], df["phase_deg"])]


def statistics_text(stats: pd.DataFrame, threshold: float) -> str:
    """The statistics-mode summary over seeds (`stats` with its best_possible_deg2 column)."""
    feasible = stats["best_possible_deg2"] < threshold
    return rp.paragraph(
        f"Statistics mode over {int(stats['seeds'].max())} seeds (each seed: stage 1 and every sweep): "
        f"success rate over feasible targets {stats.loc[feasible, 'success_rate'].mean():.3f}; "
        f"generations median of medians {stats['generations_median'].median():g}, "
        f"max {int(stats['generations_max'].max())}.")


def sweep_axis(df: pd.DataFrame) -> str:
    """The x axis of a sweep's figure: phase when one frequency has several targets, else frequency."""
    return "phase_deg" if df["frequency_hz"].nunique() == 1 and len(df) > 1 else "frequency_hz"

