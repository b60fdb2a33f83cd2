"""One joint's evolution as a JSON-ready record, and the evolved joint read back from it."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from cpg.errors import UserError
from cpg.protocols.human.evolve import JointRun, Stage
from cpg.protocols.human.network import GENE_NAMES, _gene, motor_gene_indices
from cpg.protocols.human.targets import Target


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


def load_run_records(paths: Iterable[str | Path]) -> dict[str, dict]:
    """The `run_record` JSON files of the joints, keyed by their joint."""
    records = {}
    for path in paths:
        with open(path) as fh:
            rec = json.load(fh)
        records[rec["joint"]] = rec
    return records
