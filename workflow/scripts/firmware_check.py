"""Rule firmware_check: one controller as C in every configured format, built for every target the machine has tools for,
then every format's host build against the Python float64 backend, emulated budgets, sizes; the fixed-point C run
recorded with source `firmware` (open it beside the pipeline's Python recording). One job per controller: export and
check were two jobs, and a job's start-up (imports, numba's cache) was about half of each."""

import json
from pathlib import Path

from cpg.firmware.checks import check_controller, export_and_build, firmware_run
from cpg.io.csv import write_csv
from cpg.model.controller import load_controller
from cpg.pipeline import setup
from cpg.readout.angles import record_controller_run
from cpg.record import run_metadata

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["firmware"]
path = Path(smk.params.controller_file)
ctl = load_controller(path)
for fmt, out in zip(smk.params.formats, smk.output.exports, strict=True):
    status = export_and_build(ctl, fmt, out, cfg, path)
    log(f"{ctl.name} {fmt}: built {status['built']}, not built {status['not_built']}, refused: {status['refused']}")
exports = {Path(d).name: Path(d) for d in smk.output.exports}
checks, table, c_run = check_controller(ctl, exports, cfg)
for fmt, entry in checks["formats"].items():
    log(f"{fmt}: {entry.get('agreement')} targets {list(entry.get('targets', {}))}")
Path(smk.output.checks).write_text(json.dumps(checks, indent=1, default=float) + "\n")
write_csv(table, smk.output.angles)
Path(smk.output.mcap).parent.mkdir(parents=True, exist_ok=True)
meta = run_metadata("firmware", smk.config, extra={"controller": ctl.name, "format": "fixed", "backend": "c"},
                    source="firmware")
record_controller_run(firmware_run(ctl, c_run), ctl, smk.output.mcap, smk.output.rrd, meta, source="firmware")
