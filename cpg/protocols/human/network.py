"""The Figure 54 network: gene layout, the shared half-centre and the network builders.

The half-centre CPG1 <-> CPG2 and six motor neurons with CPG1's parameters except their
tonic input: CPG3..CPG5 inhibited by CPG1, CPG6..CPG8 by CPG2. 20 genes, in `GENE_NAMES`
order: a3..a8, the six inhibitions, A3..A8, fc1, fc2.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.io.tables import read_records, record_number
from cpg.model.builders import half_centre
from cpg.model.network import COL_A, PARAM_FIELDS, Connection, Network, Neuron, t_reset_for
from cpg.model.topologies import THESIS_TABLES_HZ
from cpg.search.objectives import gene_array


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

    def params(self) -> dict[str, float]:
        """CPG1's (and CPG2's) parameters by `PARAM_FIELDS` name."""
        return dict(zip(PARAM_FIELDS, self.row()))

    def row(self, a: float | None = None) -> tuple[float, ...]:
        """Parameters in PARAM_FIELDS order (tonic input replaced by `a` for motor neurons)."""
        return (self.vthresh, self.a if a is None else a, self.b, self.ginc, self.d, self.tau, self.c, self.t_reset)


def load_table07(path: str | Path, t_reset: float, frequency_hz: float = THESIS_TABLES_HZ) -> HalfCentre:
    """The thesis' 1.5 Hz half-centre (table07) with the IFA2 reset time of docs/model.md#human-like-controller (0.3 s)."""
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
                              t_reset_for(frequency_hz), v["I12"], float(frequency_hz))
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
        params[:, i, COL_A] = genes[:, a_idx]
        weights[:, HCO.index(INHIBITOR[m]), i] = genes[:, w_idx]
    return params, weights


def build_network(hco: HalfCentre, genes, survivors: Sequence[str] = MOTOR_NEURONS, name: str = "human") -> Network:
    """One Figure 54 network (survivors only) as a `Network`."""
    genes = gene_array(genes, GENE_NAMES, "genes", UserError)[0]
    survivors = _check_survivors(survivors)
    neurons, links = half_centre(hco.params(), hco.weight, names=HCO)
    for m in survivors:
        a_idx, w_idx, _ = motor_gene_indices(m)
        neurons.append(Neuron(m, *hco.row(a=float(genes[a_idx]))))
        links.append(Connection(INHIBITOR[m], m, float(genes[w_idx])))
    return Network(neurons=tuple(neurons), connections=tuple(links), name=name)


def hco_from_config(section: Mapping) -> HalfCentre:
    """The half-centre the config names: table07 (1.5 Hz only) or the stage-1 row for frequency_hz."""
    f = float(section["frequency_hz"])
    if section["hco"] == "table07":
        if abs(f - THESIS_TABLES_HZ) > 1e-9:
            raise UserError(f"human.hco: table07 is a 1.5 Hz oscillator but human.frequency_hz is {f:g}; "
                            f"use hco: stage1 for other frequencies")
        return load_table07(section["hco_table07"], float(section["t_reset_s"]), f)
    return load_stage1_row(section["stage1_table"], f)
