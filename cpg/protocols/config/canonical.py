"""The Canonical stage's config check (thesis 13, 16.3; `cpg.protocols.canonical`): its frequencies and their runs'
size, the filter-tuning grid, cut-offs below the step's Nyquist frequency, and every frequency present in the tables
the application reads (stage 1's and stage 2's rows, table15's filters)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Mapping

from cpg.protocols.config.checks import CANONICAL_NEURONS, TRACE_BYTES_PER_NEURON_STEP, Checks, steps

#: At most this many fc2 candidates in the filter-tuning grid (canonical.filter_tuning.fc2_hz: (max - min) / step + 1).
MAX_FC2_CANDIDATES = 10_000


def check(config: Mapping[str, Any], c: Checks) -> None:
    can = config["canonical"]
    for i, f in enumerate(can["frequencies_hz"]):
        c.frequency(["canonical", "frequencies_hz", i], f)
        periods = can["settle_periods"] + max(can["output_periods"], can["check_periods"])
        c.fits(["canonical", "frequencies_hz", i], steps(periods / f, c.h) * CANONICAL_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
               f"{periods} periods at {f:g} Hz")
    fc2 = can["filter_tuning"]["fc2_hz"]
    if not fc2["min"] <= fc2["max"]:
        raise c.fail(["canonical", "filter_tuning", "fc2_hz", "min"], f"{fc2['min']!r} Hz is above max = {fc2['max']!r} Hz")
    candidates = (fc2["max"] - fc2["min"]) / fc2["step"] + 1
    if candidates > MAX_FC2_CANDIDATES:
        raise c.fail(["canonical", "filter_tuning", "fc2_hz", "step"], f"{fc2['step']!r} Hz gives {candidates:.3g} "
                     "candidates (at most 10000)")
    c.cutoff(["canonical", "filter_tuning", "fc2_hz", "max"], fc2["max"])
    for key in ("fc1", "fc2"):
        c.cutoff(["canonical", "network_filter", key], can["network_filter"][key])
        c.cutoff(["canonical", "filter_demo", key], can["filter_demo"][key])
    fd = can["filter_demo"]
    c.window(["canonical", "filter_demo", "settle_s"], fd["settle_s"], fd["duration_s"], "settling must end before the run does")
    c.cutoff(["canonical", "filter_demo", "psd_band_max_hz"], fd["psd_band_max_hz"])


def _csv_frequencies(path: str) -> set[float] | None:
    """The `frequency_hz` values of a data table (None if the file is not there yet)."""
    if not Path(path).is_file():
        return None
    with open(path, newline="", encoding="utf-8") as fh:
        return {round(float(row["frequency_hz"]), 9) for row in csv.DictReader(fh) if row.get("frequency_hz")}


def check_tables(config: Mapping[str, Any], c: Checks) -> None:
    """Every Canonical frequency has its stage-1 row, its stage-2 row and table15's filters.

    Otherwise the application job would fail after the GA stages ("no row for 1.3 Hz")."""
    ca = config["canonical"]
    needs: list[tuple[str, set[float] | None]] = [("the filters table canonical.filters_table",
                                                   _csv_frequencies(ca["filters_table"]))]
    if ca["source"] == "thesis":
        needs += [("canonical.thesis_stage1_table", _csv_frequencies(ca["thesis_stage1_table"])),
                  ("canonical.thesis_stage2_table", _csv_frequencies(ca["thesis_stage2_table"]))]
    else:
        grid = {round(float(f), 9) for f in config["stage1"]["frequencies_hz"]}
        needs.append(("the stage-1 grid stage1.frequencies_hz (results/stage1/frequency_table.csv)", grid))
        sweep = config["stage2"]["sweeps"].get(Path(ca["stage2_table"]).stem)
        if sweep is not None:
            freqs = sweep["frequencies_hz"]
            needs.append((f"stage-2 sweep stage2.sweeps.{Path(ca['stage2_table']).stem}",
                          grid if freqs == "stage1" else {round(float(f), 9) for f in freqs}))
    for where, available in needs:
        if available is None:
            continue
        missing = [f for f in ca["frequencies_hz"] if round(float(f), 9) not in available]
        if missing:
            raise c.fail(["canonical", "frequencies_hz"],
                         f"{', '.join(f'{f:g}' for f in missing)} Hz not in {where} "
                         f"(it has {', '.join(f'{f:g}' for f in sorted(available))} Hz)")
