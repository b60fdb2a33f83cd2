"""The firmware stage's section rule (rule firmware): every exported controller's checks (`cpg.firmware.checks`:
equivalence with the Python float64 backend, budgets per tick, sizes, the thesis' 21 ms), the C-vs-Python figure,
summary.json and the report section."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

import pandas as pd

from cpg.firmware.checks import report_rows
from cpg.plots.firmware import c_vs_python
from cpg.reporting import comparison_table, figure, html_table, paragraph, write_section


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write the rule's outputs `out` (figure, summary, section) from its inputs `inp` (checks, angles) and the
    pipeline config's `firmware` section."""
    cfg = config["firmware"]
    budget = cfg["budget"]
    checks = [json.loads(Path(p).read_text()) for p in inp["checks"]]
    eq_rows, cost_rows, thesis_rows, notes = report_rows(checks, cfg)
    c_vs_python(pd.read_csv(inp["angles"][0]), out["figure"])
    Path(out["summary"]).write_text(json.dumps({c["controller"]: c for c in checks}, indent=1, default=float) + "\n")
    log(f"{len(eq_rows)} equivalence rows, {len(cost_rows)} budget rows, {len(notes)} notes")
    write_section(
        out["section"], "firmware", "Firmware: the controller on the microcontroller",
        paragraph(f"Every controller the pipeline writes, exported as C (docs/firmware.md) and run for {cfg['equivalence_s']} s "
                  "against the Python float64 backend; budgets from QEMU instruction counts (Cortex-M3) and simavr cycles (AVR)."),
        # bit identity is expected of float64 only: a float32 or fixed-point build that differs is no failure
        html_table(eq_rows, caption="Equivalence with the Python float64 backend (spike agreement: fraction of its spikes)",
                   good={"bit-identical": None}),
        html_table(cost_rows, caption=f"Budgets per tick (Cortex-M3: instructions, goal {budget['cortex_m3_instructions']}; "
                   f"AVR: cycles, goal {budget['avr_fraction']:.0%} of {budget['avr_cycles']}) and sizes"),
        comparison_table(thesis_rows, caption="Thesis (21 ms per 20 ms tick) and the soft-float model of why it missed"),
        figure(out["figure"], f"C core (fixed point) vs Python float64 joint commands of {checks[0]['controller']}, "
               "difference on the right axis"),
        *(paragraph(n) for n in notes or ["Every format was built for every target."]),
    )
