"""The GA stages' config check (stage 1 OSCILLATIONS, stage 2 PHASES, thesis 15.1; `cpg.protocols.sweeps`): bounds in
order, frequencies the stage step (stage1.h_s) can represent, every stage-2 frequency with its stage-1 oscillator, and
a population whose batched run fits in memory."""

from __future__ import annotations

from typing import Any, Mapping

from cpg.protocols.config.checks import STAGE_GA_NEURONS, Checks, stage1_grid, steps
from cpg.search.ga import THESIS_POPULATION


def check_bounds(config: Mapping[str, Any], c: Checks) -> None:
    c.ordered_bounds(config, "stage1")
    c.ordered_bounds(config, "stage2")


def check(config: Mapping[str, Any], c: Checks) -> None:
    h_stage = float(config["stage1"]["h_s"])  # the stage GAs step with stage1.h_s
    grid = stage1_grid(config)
    for key in ("frequencies_hz", "extra_frequencies_hz"):
        for i, f in enumerate(config["stage1"][key]):
            c.frequency(["stage1", key, i], f, h_stage)
    for name, sweep in config["stage2"]["sweeps"].items():
        fs = sweep["frequencies_hz"]
        if fs == "stage1":
            continue
        for i, f in enumerate(fs):
            c.frequency(["stage2", "sweeps", name, "frequencies_hz", i], f, h_stage)
            if not any(abs(f - g) < 1e-9 for g in grid):
                raise c.fail(["stage2", "sweeps", name, "frequencies_hz", i],
                             f"{f!r} Hz has no stage-1 oscillator: add it to stage1.extra_frequencies_hz")
    for section in ("stage1", "stage2"):
        pop = config[section]["ga"].get("population", THESIS_POPULATION)
        slowest = min(grid) if section == "stage1" else min(
            [g for s in config["stage2"]["sweeps"].values()
             for g in (grid if s["frequencies_hz"] == "stage1" else s["frequencies_hz"])])
        c.fits([section, "ga", "population"], pop * steps(2.0 / slowest, h_stage) * STAGE_GA_NEURONS,
               f"a population of {pop} over the {slowest:g} Hz window (2 periods)")
