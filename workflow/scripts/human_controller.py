"""Combined two-leg controller, its tables and recording, figures and the report section (rule human_controller):
cpg.sections.human (the controller and its run: cpg.protocols.human.combined_run; the measurements:
cpg.protocols.human.results)."""

from cpg.pipeline import setup
from cpg.sections import human

smk = snakemake  # noqa: F821 (injected by Snakemake)
human.write(smk.input, smk.output, smk.config, setup(smk))
