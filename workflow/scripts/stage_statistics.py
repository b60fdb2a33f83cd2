"""Rule stage2_phase_statistics: success rate and generations per target over the seeds, and every
seed's runs in one long table each (the report's distributions)."""

import pandas as pd

from cpg.pipeline import setup
from cpg.protocols.sweeps import STAGE1_COLUMNS, STAGE2_COLUMNS, seed_statistics, write_table
from cpg.io.tables import read_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
seeds = [int(s) for s in smk.params.seeds]
stage1 = {s: read_table(p, STAGE1_COLUMNS) for s, p in zip(seeds, smk.input.stage1)}
stage2 = {s: read_table(p, (*STAGE2_COLUMNS, "sweep"), text=("sweep",)) for s, p in zip(seeds, smk.input.stage2)}
write_table(seed_statistics(stage1, ["frequency_hz"], "fitness_s2", smk.config["stage1"]["threshold_s2"]),
            smk.output.stage1)
write_table(seed_statistics(stage2, ["sweep", "frequency_hz", "phase_deg"], "fitness_deg2",
                            smk.config["stage2"]["threshold_deg2"]), smk.output.stage2)
for per_seed, path in ((stage1, smk.output.stage1_runs), (stage2, smk.output.stage2_runs)):
    write_table(pd.concat([df.assign(seed=seed) for seed, df in sorted(per_seed.items())], ignore_index=True), path)
log(f"statistics over seeds {seeds}")
