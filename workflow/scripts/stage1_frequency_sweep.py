"""Rule stage1_frequency_sweep: OSCILLATIONS sweep (+ extra frequencies) -> tables and GA history."""

from cpg.pipeline import setup
from cpg.protocols.sweeps import history_table, run_stage1, stage1_table, write_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
grid, extra = run_stage1(smk.config["stage1"], int(smk.config["seed"]), progress=log)
write_table(stage1_table(grid), smk.output.table)
write_table(stage1_table(extra), smk.output.extra)
write_table(history_table(grid + extra), smk.output.history)
met = sum(r.ga.converged for r in grid)
log(f"{met}/{len(grid)} grid frequencies met the threshold; {len(extra)} extra frequencies")
