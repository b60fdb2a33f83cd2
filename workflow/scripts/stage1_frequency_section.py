"""Rule stage1_frequency: figures, thesis-table replay and the report section of stage 1 (cpg.sections.stage1_frequency)."""

from cpg.pipeline import setup
from cpg.sections import stage1_frequency

smk = snakemake  # noqa: F821 (injected by Snakemake)
stage1_frequency.write(smk.input, smk.output, smk.config, setup(smk))
