"""Rule controller_checks: every written controller checked and measured, its report section (cpg.sections.controller;
the checks: cpg.protocols.controller_checks)."""

from cpg.pipeline import setup
from cpg.sections import controller

smk = snakemake  # noqa: F821 (injected by Snakemake)
controller.write(smk.input, smk.output, smk.config, setup(smk))
