"""Evolve, prune and refine one joint's Figure 54 network (rules human_controller_evolve / _seed): cpg.protocols.human.job."""

from cpg.pipeline import setup
from cpg.protocols.human.job import evolve_job

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
evolve_job(smk.config, smk.wildcards.joint, int(smk.params.seed), smk.input.cycle, smk.output, log)
log("done")
