"""Rule half_centre: the report section (thesis chapters 8-10 against this project's runs; `cpg.protocols.half_centre_report`)."""

import json

from cpg import reporting as rp
from cpg.pipeline import setup
from cpg.protocols.half_centre_report import section_parts

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
with open(smk.input.runs) as fh:
    runs = json.load(fh)
with open(smk.input.search) as fh:
    search = json.load(fh)
rp.write_section(smk.output.section, "half_centre", "Half-centre oscillators (thesis chapters 8-10)",
                 *section_parts(runs, search, smk.config["half_centre"], smk.input))
log("section written")
