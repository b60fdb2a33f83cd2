"""Rule half_centre: the report section (thesis chapters 8-10 against this project's runs; cpg.sections.half_centre)."""

from cpg.pipeline import setup
from cpg.sections import half_centre

smk = snakemake  # noqa: F821 (injected by Snakemake)
half_centre.write(smk.input, smk.output, smk.config, setup(smk))
