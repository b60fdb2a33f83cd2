"""Rule firmware_export: one controller as C in one format, built for every target the machine has tools for."""

from pathlib import Path

from cpg.firmware.checks import export_and_build
from cpg.model.controller import load_controller
from cpg.pipeline import setup

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["firmware"]
path = Path(smk.params.controller_file)
ctl = load_controller(path)
status = export_and_build(ctl, smk.wildcards.fmt, smk.output[0], cfg, path)
log(f"{ctl.name} {smk.wildcards.fmt}: built {status['built']}, not built {status['not_built']}, "
    f"refused: {status['refused']}")
