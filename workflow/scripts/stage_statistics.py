"""Rule stage2_phase_statistics: success rate and generations per target over the seeds."""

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
log(f"statistics over seeds {seeds}")
