"""Rule stage2_phase: figures, thesis-table replay and the report section of stage 2 (cpg.sections.stage2_phase)."""

from cpg.pipeline import setup
from cpg.sections import stage2_phase

smk = snakemake  # noqa: F821 (injected by Snakemake)
stage2_phase.write(smk.input, smk.output, smk.config, setup(smk))
