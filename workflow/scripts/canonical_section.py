"""Rule canonical: the report fragment (filter design, 1.5 Hz networks, Canonical application; cpg.sections.canonical)."""

from cpg.pipeline import setup
from cpg.sections import canonical

smk = snakemake  # noqa: F821
canonical.write(smk.input, smk.output, smk.config, setup(smk))
