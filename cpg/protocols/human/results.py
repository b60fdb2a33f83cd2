"""What the human_controller rule measures: each evolved joint's trajectories and summer shares,
and the combined controller's design run (left-leg MSE, the right leg's shift), plus the summary."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np

from cpg.model.controller import Controller
from cpg.protocols.controller_design import batch_run
from cpg.protocols.human.combined import LegShift, right_leg_shift
from cpg.protocols.human.evolve import summer_shares
from cpg.protocols.human.fitness import ControllerFitness, Evaluation, mse
from cpg.protocols.human.network import JOINTS, HalfCentre
from cpg.protocols.human.records import JointController, controller_from_record
from cpg.protocols.human.targets import Target
from cpg.sim.kernel import steps_for

START, THESIS_PROTOCOL, FINAL = "start (table16)", "thesis protocol", "final"


@dataclass
class JointResult:
    """One joint's final network measured again from its run record."""

    final: JointController
    evaluation: Evaluation  # the final network's fitness run
    shares: dict[str, float]  # survivor -> share of the summer
    curves: dict[str, np.ndarray]  # START / THESIS_PROTOCOL / FINAL -> angle at the target's samples
    mses: dict[str, float]  # the same keys -> MSE (deg^2)

    @property
    def signs(self) -> dict[str, float]:
        return self.final.summer()

    @property
    def spike_run(self) -> tuple[Evaluation, JointController, list[str]]:
        """(evaluation, controller, neuron names) as `cpg.plots.human.plot_spikes` takes them."""
        return self.evaluation, self.final, ["CPG1", "CPG2", *self.final.survivors]


def joint_result(hco: HalfCentre, record: Mapping, target: Target, initial: np.ndarray) -> JointResult:
    """Re-run a joint's start (table16 genes), thesis-protocol and final networks on its target."""
    final = controller_from_record(record)
    ev = ControllerFitness(hco, target, final.survivors).evaluate(final.genes)
    full = ControllerFitness(hco, target)
    start = float(full(initial)[0])
    thesis_ctl = controller_from_record(record, "pruned")
    curves = {
        START: full.evaluate(initial).sampled[0],
        THESIS_PROTOCOL: ControllerFitness(hco, target, thesis_ctl.survivors).evaluate(thesis_ctl.genes).sampled[0],
        FINAL: ev.sampled[0],
    }
    mses = {START: start, THESIS_PROTOCOL: record["pruned"]["mse_deg2"], FINAL: record[record["final"]]["mse_deg2"]}
    return JointResult(final, ev, summer_shares(final.genes, final.survivors, ev.result.raster[0]), curves, mses)


@dataclass
class CombinedDesign:
    """The combined controller's design run (from rest, every update)."""

    angles: dict[str, np.ndarray]  # joint name -> deg at every update
    legs: LegShift
    left_mse: dict[str, float]  # per joint: the left leg against the target, sampled as the fitness samples


def combined_design(ctl: Controller, targets: Mapping[str, Target], period_s: float, periods: int,
                    joints: Sequence[str] = JOINTS) -> CombinedDesign:
    """Run `ctl` from rest for `periods` periods and compare the legs with each other and the left one with its target."""
    net = ctl.network
    design = batch_run(ctl, steps_for(periods * period_s, net.h))
    angles = {name: design.angles_deg[name] for name in ctl.joint_names}
    legs = right_leg_shift(angles, np.flatnonzero(design.raster[:, net.index("CPG1")]), net.h, period_s, joints,
                           duration_s=periods * period_s)
    left_mse = {j: float(mse(targets[j].angle_deg,
                             angles[f"left_{j}"][np.rint((period_s + targets[j].t_s) / net.h).astype(int)]))
                for j in joints}
    return CombinedDesign(angles, legs, left_mse)


def summary(hco: HalfCentre, cfg: Mapping, records: Mapping[str, Mapping], results: Mapping[str, JointResult],
            combined: CombinedDesign, n_neurons: int, playback_samples: int, startup, h: float,
            joints: Sequence[str] = JOINTS) -> dict:
    """The JSON summary of the human stage (results/human/summary.json)."""
    legs = combined.legs
    return {
        "frequency_hz": hco.frequency_hz, "leg": cfg["leg"], "seed": int(cfg["seed"]),
        "joints": {j: {"thesis_protocol_mse_deg2": records[j]["pruned"]["mse_deg2"],
                       "thesis_protocol_survivors": records[j]["pruned"]["survivors"],
                       "final_mse_deg2": records[j][records[j]["final"]]["mse_deg2"],
                       "final_survivors": records[j][records[j]["final"]]["survivors"],
                       "summer_shares": results[j].shares, "start_mse_deg2": results[j].mses[START],
                       "generations": {s: records[j][s]["generations"] for s in ("evolved", "pruned", "refined")
                                       if records[j][s]},
                       "combined_left_mse_deg2": combined.left_mse[j],
                       "right_vs_left_max_dev_deg": legs.deviation_deg[j],
                       "right_vs_left_at_half_T_max_dev_deg": legs.half_period_deviation_deg[j],
                       "right_vs_left_last_period_max_dev_deg": legs.last_period_deviation_deg[j]} for j in joints},
        "combined_neurons": n_neurons, "oscillator_period_steps": legs.oscillator_period_steps,
        "playback_samples": playback_samples, "startup": asdict(startup), "right_leg_shift_s": legs.shift_steps * h,
    }
