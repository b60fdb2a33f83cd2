"""Rule gait_ingest: human gait time series -> results/gait/cycle.csv, figure, summary, report section
(cpg.sections.gait; the ingest: cpg.gait.ingest_gait)."""

from cpg.pipeline import setup
from cpg.sections import gait

smk = snakemake  # noqa: F821 (injected by Snakemake)
gait.write(smk.input, smk.output, smk.config, setup(smk))
