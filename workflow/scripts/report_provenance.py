"""Provenance block of the report: config hash, commit, package versions."""

import json

from cpg.pipeline import setup
from cpg.record import run_metadata

log = setup(snakemake)  # noqa: F821 (injected by Snakemake)
meta = run_metadata(stage="report", config=snakemake.config)  # noqa: F821
with open(snakemake.output[0], "w") as f:  # noqa: F821
    json.dump(meta, f, indent=2, sort_keys=True)
log("provenance written")
