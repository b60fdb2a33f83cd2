"""The half-centre stage's report section (thesis chapters 8-10 against this project's runs): the rows and text
are `cpg.protocols.half_centre_report`, the figures the runs' (rules half_centre_runs, half_centre_nsga2)."""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

from cpg import reporting as rp
from cpg.protocols.half_centre_report import section_parts


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]` from the rule's inputs `inp` (runs, search and the figures) and the pipeline config."""
    with open(inp["runs"]) as fh:
        runs = json.load(fh)
    with open(inp["search"]) as fh:
        search = json.load(fh)
    rp.write_section(out["section"], "half_centre", "Half-centre oscillators (thesis chapters 8-10)",
                     *section_parts(runs, search, config["half_centre"], inp))
    log("section written")
