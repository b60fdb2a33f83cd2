"""The Canonical stage's report section (filter design, the 1.5 Hz networks, the Canonical application; thesis 13,
16.3): the rows and text are `cpg.protocols.canonical_report`, the figures the run rules'."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

from cpg.protocols.canonical_report import section_parts
from cpg.reporting import write_section


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]` from the rule's inputs `inp` (filter_design, networks, application and their figures)."""
    filt, nets, app = (json.loads(Path(p).read_text()) for p in (inp["filter_design"], inp["networks"], inp["application"]))
    write_section(out["section"], "canonical", "From spikes to joint angles: filter, walking networks, Canonical application",
                  *section_parts(filt, nets, app, config, inp))
    log(f"wrote {out['section']}")
