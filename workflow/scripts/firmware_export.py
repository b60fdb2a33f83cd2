"""Rule firmware_export: one controller as C in every configured format, built for every target the machine has tools for."""

from pathlib import Path

from cpg.firmware.checks import export_and_build
from cpg.model.controller import load_controller
from cpg.pipeline import setup

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["firmware"]
path = Path(smk.params.controller_file)
ctl = load_controller(path)
for fmt, out in zip(smk.params.formats, smk.output.exports, strict=True):
    status = export_and_build(ctl, fmt, out, cfg, path)
    log(f"{ctl.name} {fmt}: built {status['built']}, not built {status['not_built']}, refused: {status['refused']}")
