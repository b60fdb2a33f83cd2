"""Stage 1's report section (OSCILLATIONS, thesis 15.1.1 against this project's sweep): the
thesis-vs-ours rows, the table12 rows table14 reprints with another ginc, and the section's text;
the workflow script draws the figures (a layer above) and puts the parts in order.
"""

from __future__ import annotations

from typing import Mapping

import pandas as pd

from cpg import reporting as rp

#: the thesis' most generations any stage-1 frequency needed (Figure 58)
THESIS_MAX_GENERATIONS = 3
#: the oscillator columns table14 reprints from table12 (same frequency, vthresh, a, b, d, tau)
SHARED = ["frequency_hz", "vthresh", "a", "b", "d", "tau"]


def threshold_text(threshold: float) -> str:
    """The fitness threshold as printed: 9e-06 -> 9e-6."""
    return f"{threshold:g}".replace("e-0", "e-").replace("e+0", "e+")


def reprinted_rows(table12: pd.DataFrame, table14: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """table12's oscillators that table14 reprints with a different ginc (the thesis: its 0.5 Hz row,
    0.0224 instead of 0.02), carrying table14's ginc, and the caption of their replay."""
    both = table12.merge(table14[[*SHARED, "ginc"]].rename(columns={"ginc": "ginc_table14"}), on=SHARED)
    both = both[both["ginc"] != both["ginc_table14"]].drop_duplicates(SHARED)
    caption = "Table12's " + "; ".join(
        f"{r.frequency_hz:g} Hz row with table14's ginc = {r.ginc_table14:g} (table12: {r.ginc:g})" for r in both.itertuples())
    return both.assign(ginc=both["ginc_table14"])[table12.columns], caption


def comparison_rows(table: pd.DataFrame, thesis: pd.DataFrame, replays: Mapping[str, pd.DataFrame],
                    threshold: float, seed: int) -> list[dict]:
    """Frequencies met, generations against the thesis' Figure 58, frequency error, table12 replays."""
    met = int((table["fitness_s2"] < threshold).sum())
    n = len(thesis)
    return [
        dict(quantity=f"frequencies meeting fitness < {threshold_text(threshold)} s^2", thesis=f"{n}/{n}",
             ours=f"{met}/{len(table)}", match="yes" if met == len(table) else "no"),
        dict(quantity="max generations per frequency", thesis=THESIS_MAX_GENERATIONS, ours=int(table["generations"].max()),
             match="yes" if table["generations"].max() <= THESIS_MAX_GENERATIONS else "no", better="lower",
             note=f"seed {seed}; over seeds see below"),
        dict(quantity="mean generations per frequency", thesis="–", ours=round(float(table["generations"].mean()), 2)),
        dict(quantity="worst |measured - desired| frequency", unit="Hz", thesis="–",
             ours=float((table["measured_frequency_hz"] - table["frequency_hz"]).abs().max())),
        dict(quantity="table12 rows reproducing in our simulator (split / joint RK4)", thesis=f"{n}/{n}",
             ours=f"{(replays['split']['reproduces'] == 'yes').sum()} / {(replays['joint']['reproduces'] == 'yes').sum()}",
             note="printed to 2 decimals: the slow rows cannot reproduce (docs/ga.md)"),
    ]


def introduction(threshold: float, max_generations: int, population: int, seed: int, integrator: str) -> str:
    return rp.paragraph(
        "OSCILLATIONS (docs/ga.md): the half-centre CPG1-CPG2 is evolved by the breeder GA (docs/ga.md) for every "
        f"frequency in turn, each seeded by the previous frequency's best (behavioural memory), from the table10 "
        f"trial solution; stop at fitness < {threshold_text(threshold)} s^2 or after {max_generations} generations; "
        f"population {population}, seed {seed}, integrator {integrator}.")
