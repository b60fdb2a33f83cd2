"""Network building blocks shared by every stage: a neuron from named parameters, the half-centre.

The half-centre (two identical neurons, CPG1 and CPG2, inhibiting each other) is the
oscillator of every stage: chapter 8-10's half-centre, stage 1's OSCILLATIONS, the human
controller's CPG1 <-> CPG2 and the walking networks' left pair. The stage GAs build the
same pair as parameter arrays for the batched kernel (`cpg.search.objectives`), which
`Network`s of this builder reproduce.
"""

from __future__ import annotations

from typing import Mapping, Sequence

from cpg.errors import UserError
from cpg.model.network import PARAM_FIELDS, REQUIRED_FIELDS, Connection, Neuron

HCO_NAMES = ("CPG1", "CPG2")


def neuron(name: str, params: Mapping[str, float | None]) -> Neuron:
    """A `Neuron` from a mapping of `PARAM_FIELDS` (c defaults to 0, no t_reset means plain IFA)."""
    unknown = sorted(set(params) - set(PARAM_FIELDS))
    if unknown:
        raise UserError(f"neuron {name}: unknown parameter(s) {', '.join(unknown)}")
    missing = [f for f in REQUIRED_FIELDS if f not in params]
    if missing:
        raise UserError(f"neuron {name}: missing parameter(s) {', '.join(missing)}")
    return Neuron(name=name, **{k: (None if v is None else float(v)) for k, v in params.items()})


def half_centre(params: Mapping[str, float | None], i12: float, i21: float | None = None,
                names: Sequence[str] = HCO_NAMES) -> tuple[list[Neuron], list[Connection]]:
    """Two neurons with `params` and mutual inhibition: i12 from the first to the second, i21 (default i12) back."""
    first, second = names
    neurons = [neuron(first, params), neuron(second, params)]
    links = [Connection(first, second, float(i12)), Connection(second, first, float(i12 if i21 is None else i21))]
    return neurons, links
