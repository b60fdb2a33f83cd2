"""Rule firmware: the report section (budgets, sizes, equivalence, C vs Python angles, the thesis' 21 ms;
cpg.sections.firmware, its rows: cpg.firmware.checks.report_rows)."""

from cpg.pipeline import setup
from cpg.sections import firmware

smk = snakemake  # noqa: F821 (injected by Snakemake)
firmware.write(smk.input, smk.output, smk.config, setup(smk))
