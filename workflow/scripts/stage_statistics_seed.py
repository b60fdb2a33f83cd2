"""Rule stage2_phase_seed: stages 1 and 2 (every configured sweep) repeated with one seed."""

import pandas as pd

from cpg.pipeline import setup
from cpg.protocols.sweeps import run_stage1, run_stage2, stage1_table, stage2_table, write_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
seed = int(smk.wildcards.seed)
cfg = smk.config
grid, extra = run_stage1(cfg["stage1"], seed)
write_table(stage1_table(grid + extra), smk.output.stage1)
oscillators = {r.target.frequency_hz: r.ga.best_genes for r in grid + extra}
frames = []
for name in cfg["stage2"]["sweeps"]:
    frames.append(stage2_table(run_stage2(name, cfg["stage2"], cfg["stage1"], oscillators, seed)).assign(sweep=name))
    log(f"seed {seed}: sweep {name} done")
write_table(pd.concat(frames, ignore_index=True), smk.output.stage2)
