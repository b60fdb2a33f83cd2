"""Report sections, one module per stage: a stage's whole section (its figures through `cpg.plots`, its rows and
text from the stage's `cpg.protocols.<stage>_report`, the order of the parts) written by one `write` function the
stage's `workflow/scripts/<stage>_section.py` calls with the rule's inputs, outputs and config.

The layer above `cpg.plots`: figures are drawn here, never in `cpg.protocols` (docs/architecture.md, "Report sections").
"""
