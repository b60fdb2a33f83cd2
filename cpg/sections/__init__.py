"""Report sections, one module per stage: a stage's whole section in one place: its rows and text (the
thesis-vs-ours rows, the thesis numbers it compares with, the prose; `section_parts` and helpers, tested on their
own) and `write(inp, out, config, log)`, the section rule's body, which reads the rule's inputs, draws the figures
(`cpg.plots`), puts the parts in order and writes section.html. The stage's `workflow/scripts/<stage>_section.py`
calls `write` and nothing else.

The layer above `cpg.plots`: figures are drawn here, never in `cpg.protocols` (docs/architecture.md).
"""
