"""The firmware stage's config check (`cpg.firmware`): the export's range run and the C-vs-Python equivalence run long
enough for a period, short enough to run, and the plotted stretch inside the equivalence run."""

from __future__ import annotations

from typing import Any, Mapping

from cpg.protocols.config.checks import CANONICAL_NEURONS, HUMAN_COMBINED_NEURONS, Checks

#: A firmware range or equivalence run may take at most this many neuron updates (the export's own
#: limit, `cpg.firmware.export.MAX_RANGE_RUN_UPDATES`), counted for the largest controller exported:
#: the combined human controller (`HUMAN_COMBINED_NEURONS`) or a Canonical application one (`CANONICAL_NEURONS`).
FIRMWARE_MAX_UPDATES = 3e7


def check(config: Mapping[str, Any], c: Checks) -> None:
    h = c.h
    fw = config["firmware"]
    exported = ([config["human"]["frequency_hz"]] if fw["controllers"]["human"] else []) + \
        (list(config["canonical"]["frequencies_hz"]) if fw["controllers"]["canonical"] else [])
    neurons = HUMAN_COMBINED_NEURONS if fw["controllers"]["human"] else CANONICAL_NEURONS
    for key in ("range_run_s", "equivalence_s"):
        seconds = fw[key]
        updates = seconds / h * neurons
        if updates > FIRMWARE_MAX_UPDATES:
            raise c.fail(["firmware", key], f"{seconds!r} s is {updates:.3g} neuron updates of a {neurons}-neuron "
                         f"controller, more than the {FIRMWARE_MAX_UPDATES:.0e} the export allows (at most "
                         f"{FIRMWARE_MAX_UPDATES / neurons * h:g} s)")
        if exported and seconds < 1.0 / min(exported):
            raise c.fail(["firmware", key], f"{seconds!r} s is shorter than one period of the slowest exported "
                         f"controller ({min(exported):g} Hz: {1.0 / min(exported):g} s); the ranges would miss "
                         "part of its cycle")
    if fw["plot_s"] > fw["equivalence_s"]:
        raise c.fail(["firmware", "plot_s"], f"{fw['plot_s']!r} s is longer than the equivalence run it plots "
                     f"(equivalence_s = {fw['equivalence_s']!r} s)")
