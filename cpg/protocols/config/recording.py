"""The recordings' and the gait cycle's config check (`cpg.protocols.stage_recordings`, `cpg.gait`): sizes that fit."""

from __future__ import annotations

from typing import Any, Mapping

from cpg.protocols.config.checks import CANONICAL_NEURONS, GAIT_BYTES_PER_SAMPLE, TRACE_BYTES_PER_NEURON_STEP, Checks, stage1_grid, steps

#: At most this many samples in the resampled gait cycle (gait.samples_per_cycle).
MAX_GAIT_SAMPLES = 1_000_000


def check(config: Mapping[str, Any], c: Checks) -> None:
    periods = config["recording"]["periods"]
    slowest = min(stage1_grid(config) + list(config["canonical"]["frequencies_hz"]))
    c.fits(["recording", "periods"], steps(periods / slowest, c.h) * CANONICAL_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
           f"{periods!r} recorded periods at {slowest:g} Hz")
    n = config["gait"]["samples_per_cycle"]
    c.fits(["gait", "samples_per_cycle"], n * GAIT_BYTES_PER_SAMPLE, f"{n} samples per cycle")
    if n > MAX_GAIT_SAMPLES:
        raise c.fail(["gait", "samples_per_cycle"], f"{n} samples per cycle is more than 1000000")
