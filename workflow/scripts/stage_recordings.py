"""Rules stage1_frequency_record / stage2_phase_record: best network of every target -> MCAP + .rrd
(which runs: cpg.protocols.stage_recordings)."""

from pathlib import Path

import pandas as pd

from cpg.io.tables import read_table
from cpg.pipeline import setup
from cpg.protocols.stage_recordings import stage1_recordings, stage2_recordings
from cpg.protocols.sweeps import STAGE1_COLUMNS, oscillators_from_table
from cpg.record import record_simulation, run_metadata
from cpg.sim.kernel import simulate

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg, stage = smk.config, smk.params.stage
periods = float(cfg["recording"]["periods"])
net_kw = dict(h=cfg["stage1"]["h_s"], integrator=cfg["stage1"]["integrator"])
out = Path(smk.output.directory)
out.mkdir(parents=True, exist_ok=True)
stage1 = pd.concat([read_table(p, STAGE1_COLUMNS) for p in (smk.input.table, smk.input.extra)], ignore_index=True)
if stage == "stage1_frequency":
    runs = stage1_recordings(stage1, periods, net_kw)
else:
    for path in smk.input.sweeps:
        (out / Path(path).stem).mkdir(exist_ok=True)
    runs = stage2_recordings(smk.input.sweeps, oscillators_from_table(stage1), periods, net_kw)
for name, net, duration, extra in runs:
    meta = run_metadata(stage, cfg, int(cfg["seed"]), extra)
    record_simulation(simulate(net, duration, traces=True), net, out / f"{name}.mcap", out / f"{name}.rrd", stage=stage, metadata=meta)
log(f"recordings written to {out}")
