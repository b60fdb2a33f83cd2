"""Rule firmware_check: every format's host build against the Python float64 backend, emulated budgets, sizes;
the fixed-point C run recorded with source `firmware` (open it beside the pipeline's Python recording)."""

import json
from pathlib import Path

import numpy as np

from cpg.firmware.checks import check_controller
from cpg.io.csv import write_csv
from cpg.model.controller import load_controller
from cpg.pipeline import setup
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata
from cpg.sim.instance import Run

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["firmware"]
ctl = load_controller(smk.params.controller_file)
exports = {Path(d).name: Path(d) for d in smk.input.exports}
checks, table, c_run = check_controller(ctl, exports, cfg)
for fmt, entry in checks["formats"].items():
    log(f"{fmt}: {entry.get('agreement')} targets {list(entry.get('targets', {}))}")
Path(smk.output.checks).write_text(json.dumps(checks, indent=1, default=float) + "\n")
write_csv(table, smk.output.angles)
Path(smk.output.mcap).parent.mkdir(parents=True, exist_ok=True)
if c_run is None:  # no fixed-point host build on this machine: the recordings say so by being empty runs
    c_run = (np.zeros((ctl.steps_per_tick, ctl.network.n), dtype=np.uint8), np.zeros((1, len(ctl.joints))))
raster, commands = c_run
run = Run(ctl.initial_state().step, ctl.steps_per_tick, ctl.network.h, raster, commands, commands,
          np.zeros(commands.shape, dtype=bool))
meta = run_metadata("firmware", smk.config, extra={"controller": ctl.name, "format": "fixed", "backend": "c"},
                    source="firmware")
record_controller_run(run, ctl, smk.output.mcap, smk.output.rrd, meta, source="firmware")
