"""Rule physics: the report section (validation, verdict in both readings, disturbance baseline, sensitivity, margins,
videos; cpg.sections.physics, its rows: cpg.physics.report)."""

from cpg.pipeline import setup
from cpg.sections import physics

smk = snakemake  # noqa: F821
physics.write(smk.input, smk.output, smk.config, setup(smk))
