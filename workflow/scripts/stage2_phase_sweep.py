"""Rule stage2_phase_sweep: one PHASES sweep (wildcard `sweep`) on the stage-1 oscillators."""

import pandas as pd

from cpg.pipeline import setup
from cpg.protocols.sweeps import STAGE1_COLUMNS, history_table, oscillators_from_table, run_stage2
from cpg.io.tables import read_table
from cpg.protocols.sweeps import stage2_table, write_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
stage1 = pd.concat([read_table(p, STAGE1_COLUMNS) for p in (smk.input.table, smk.input.extra)], ignore_index=True)
oscillators = oscillators_from_table(stage1, "results/stage1 tables")
results = run_stage2(smk.wildcards.sweep, smk.config["stage2"], smk.config["stage1"], oscillators,
                     int(smk.config["seed"]), progress=log)
write_table(stage2_table(results), smk.output.table)
write_table(history_table(results), smk.output.history)
log(f"{sum(r.ga.converged for r in results)}/{len(results)} targets met the threshold")
