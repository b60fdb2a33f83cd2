"""Evolved joints as controllers: one joint alone, and both legs on one half-centre."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from cpg.analysis.bursts import burst_onset_steps
from cpg.errors import UserError
from cpg.model.controller import Controller
from cpg.model.builders import half_centre
from cpg.model.network import Connection, Network, Neuron
from cpg.protocols.controller_design import Limits, design_controller
from cpg.model.readout import Joint, JointMapping
from cpg.model.readout import FilterParams
from cpg.protocols.human.fitness import fitness_window_steps
from cpg.protocols.human.network import HCO, INHIBITOR, JOINTS, LEGS, OTHER_HCO, HalfCentre, build_network, motor_gene_indices
from cpg.protocols.human.records import JointController


def neuron_name(leg: str, joint: str, motor: str) -> str:
    return f"{leg}_{joint}_{motor}"


def joint_mapping(controllers: Sequence[JointController], legs: Sequence[str] = ("left",),
                  plain_names: bool = False) -> JointMapping:
    """The `cpg.readout.angles` joint mapping (summer weights, filter, range) of evolved joints.

    ``plain_names``: the neurons keep their Figure 54 names (a single-joint network);
    otherwise they are prefixed ``<leg>_<joint>_`` as in `combined_network`.
    """
    joints = []
    for leg in legs:
        for ctl in controllers:
            fc1, fc2 = ctl.filter_hz()
            terms = tuple((m if plain_names else neuron_name(leg, ctl.joint, m), w) for m, w in ctl.summer().items())
            joints.append(Joint(f"{leg}_{ctl.joint}", terms, ctl.range_deg[0], ctl.range_deg[1], FilterParams(fc1, fc2)))
    return JointMapping(tuple(joints))


def combined_network(hco: HalfCentre, controllers: Sequence[JointController], name: str = "human_combined") -> Network:
    """Hip and knee networks on one half-centre, for both legs.

    The left leg is each controller as evolved; the right leg's copies are inhibited by
    the other half-centre neuron (CPG1 <-> CPG2), which fires half a period later, so the
    right leg runs 180 deg behind. All motor neurons come after the half-centre, so in
    the thesis' update order each sees exactly the inputs it saw when it was evolved:
    the left leg's spikes are identical to the separate networks'.
    """
    neurons, links = half_centre(hco.params(), hco.weight, names=HCO)
    for leg in LEGS:
        for ctl in controllers:
            for m in ctl.survivors:
                a_idx, w_idx, _ = motor_gene_indices(m)
                nm = neuron_name(leg, ctl.joint, m)
                neurons.append(Neuron(nm, *hco.row(a=float(ctl.genes[a_idx]))))
                source = INHIBITOR[m] if leg == "left" else OTHER_HCO[INHIBITOR[m]]
                links.append(Connection(source, nm, float(ctl.genes[w_idx])))
    return Network(neurons=tuple(neurons), connections=tuple(links), name=name)


def combined_controller(hco: HalfCentre, controllers: Sequence[JointController], limits: Limits,
                        servo_tick_s: float, warm_start_ticks: int | None, name: str = "human_combined",
                        provenance: Mapping | None = None) -> Controller:
    """The two-leg controller: `combined_network`, every joint scaled with the evolved (left) leg's gains.

    The gains are those the fitness set: the extremes of the left leg's filtered signal over
    the second period. The right leg is the same controller half a period later, so it uses
    the same gains: its own second-period window would catch a different part of the
    start-up transient and give it different gains (docs/human_controller.md, "Right leg").
    """
    net = combined_network(hco, controllers, name)
    mapping = joint_mapping(controllers, LEGS)
    reference = {f"{leg}_{c.joint}": f"left_{c.joint}" for leg in LEGS for c in controllers}
    return design_controller(net, mapping, limits, fitness_window_steps(1.0 / hco.frequency_hz, net.h),
                             warm_start_ticks, reference=reference, servo_tick_s=servo_tick_s, name=name,
                             provenance=provenance)


@dataclass(frozen=True)
class LegShift:
    """How well the right leg repeats the left one some steps later (`right_leg_shift`).

    Deviations are max |right(t + shift) - left(t)| in degrees, per joint.
    """

    shift_steps: int  # the best shift found
    half_period_steps: int  # round(T / 2 / h), the centre of the search
    oscillator_period_steps: int  # median interval of the half-centre neuron's burst onsets
    deviation_deg: dict[str, float]  # at the best shift, from t = T to the end
    half_period_deviation_deg: dict[str, float]  # at exactly T/2, from t = T to the end
    last_period_deviation_deg: dict[str, float]  # at the best shift, over about the run's last period


def right_leg_shift(
    angles: Mapping[str, np.ndarray],
    hco_spike_steps: np.ndarray,
    h: float,
    period_s: float,
    joints: Sequence[str] = JOINTS,
    *,
    duration_s: float | None = None,
    search_steps: int = 20,
    tail_steps: int = 25,
    burst_gap_fraction: float = 0.25,
    last_period_from_end: float = 1.5,
) -> LegShift:
    """Find the step shift by which the right leg follows the left one (combined controller).

    angles: ``left_<joint>`` and ``right_<joint>`` series (deg, one value per step h from
    t = 0) of a `combined_network` run, e.g. `combined_angles`; hco_spike_steps: the
    steps where the half-centre neuron driving the left leg (CPG1) spiked; period_s: T.

    The right leg runs half the oscillator's own period behind, which need not be T/2
    (the oscillator's period is not exactly T, and an odd number of steps halves into
    two different shifts), so the shift is searched over half ± ``search_steps`` steps,
    half = round(T / 2 / h): the one minimising the sum over ``joints`` of the maximum
    deviation from t = T (past the fitness' first period). Every comparison window
    stops ``tail_steps`` before the run's end minus ``half`` so the shifted right leg
    stays inside the run (tail_steps must be at least search_steps). The "last period"
    window starts ``last_period_from_end`` periods before the run's end (its length is
    then about one period), or at t = T if that is later. The oscillator's own period is
    the median interval between burst onsets (`cpg.analysis.bursts`): spikes after a silence of
    at least ``burst_gap_fraction`` T. ``duration_s`` is the simulated time (default: the series'
    (length - 1) h).
    """
    if tail_steps < search_steps:
        raise UserError(f"right_leg_shift: tail_steps ({tail_steps}) must be at least search_steps ({search_steps})")
    series = {f"{leg}_{j}": np.asarray(angles[f"{leg}_{j}"], dtype=np.float64) for j in joints for leg in LEGS}
    n = min(len(s) for s in series.values())
    if duration_s is None:
        duration_s = (n - 1) * h
    half = int(round(period_s / 2 / h))
    start = int(round(period_s / h))
    last = max(start, int(round((duration_s - last_period_from_end * period_s) / h)))
    if n - start - half - tail_steps < 1:
        raise UserError(f"right_leg_shift: {n} steps are too short for a period of {period_s:g} s")
    steps = np.asarray(hco_spike_steps, dtype=np.int64)
    onsets = burst_onset_steps(steps, h, period_s, burst_gap_fraction)
    osc_steps = int(np.median(np.diff(onsets))) if onsets.size > 1 else 0

    def deviation(joint: str, shift: int, first: int = start) -> float:
        length = n - first - half - tail_steps
        right, left = series[f"right_{joint}"], series[f"left_{joint}"]
        return float(np.max(np.abs(right[first + shift:first + shift + length] - left[first:first + length])))

    best = min(range(half - search_steps, half + search_steps + 1), key=lambda k: sum(deviation(j, k) for j in joints))
    return LegShift(
        shift_steps=best, half_period_steps=half, oscillator_period_steps=osc_steps,
        deviation_deg={j: deviation(j, best) for j in joints},
        half_period_deviation_deg={j: deviation(j, half) for j in joints},
        last_period_deviation_deg={j: deviation(j, best, last) for j in joints},
    )


def joint_controller(hco: HalfCentre, ctl: JointController, limits: Limits, servo_tick_s: float,
                     warm_start_ticks: int | None, leg: str = "left", provenance: Mapping | None = None) -> Controller:
    """One joint's pruned network as a controller, scaled exactly as its fitness scaled it."""
    net = build_network(hco, ctl.genes, ctl.survivors, name=f"human_{ctl.joint}")
    mapping = joint_mapping([ctl], [leg], plain_names=True)
    return design_controller(net, mapping, limits, fitness_window_steps(1.0 / hco.frequency_hz, net.h),
                             warm_start_ticks, servo_tick_s=servo_tick_s, name=net.name, provenance=provenance)
