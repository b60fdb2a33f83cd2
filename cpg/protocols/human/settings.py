"""The human-like controller's settings, typed and built once from the validated config at the script boundary
(rules human_controller_evolve / _seed and human_controller): the half-centre the config names, the leg, the
walking frequency and sample spacing of the targets, the GA's start genes (table16's column), and the written
controllers' joint limits, servo tick and start-up policy."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from cpg.gait import GaitCycle
from cpg.protocols.controller_design import Limits, warm_start_ticks
from cpg.protocols.human.network import HalfCentre, hco_from_config, load_initial_genes
from cpg.protocols.human.targets import Target, make_target


@dataclass(frozen=True)
class HumanSettings:
    hco: HalfCentre
    leg: str
    frequency_hz: float
    sample_spacing_s: float
    initial: np.ndarray  # the 20 start genes, GENE_NAMES order
    limits: Limits
    servo_tick_s: float
    controller: Mapping[str, Any]  # the config's controller section (its start-up policy)

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> "HumanSettings":
        cfg, ccfg = config["human"], config["controller"]
        return cls(hco_from_config(cfg), cfg["leg"], float(cfg["frequency_hz"]), float(cfg["sample_spacing_s"]),
                   load_initial_genes(cfg["initial_genes"], cfg["initial_column"]), Limits.from_config(ccfg),
                   float(ccfg["servo_tick_s"]), ccfg)

    def target(self, cycle: GaitCycle, joint: str) -> Target:
        """`joint` of the configured leg over one period at the configured frequency (the fitness' target)."""
        return make_target(cycle, self.leg, joint, self.frequency_hz, self.sample_spacing_s)

    def warm_start_ticks(self, period_s: float) -> int | None:
        """The written controllers' start-up ticks (`controller.startup`; None = cold)."""
        return warm_start_ticks(self.controller, period_s)
