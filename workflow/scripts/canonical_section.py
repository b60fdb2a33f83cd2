"""Rule canonical: the report fragment (filter design, 1.5 Hz networks, Canonical application; `cpg.protocols.canonical_report`)."""

import json
from pathlib import Path

from cpg.pipeline import setup
from cpg.protocols.canonical_report import section_parts
from cpg.reporting import write_section

smk = snakemake  # noqa: F821
log = setup(smk)
inp = smk.input
filt, nets, app = (json.loads(Path(p).read_text()) for p in (inp.filter_design, inp.networks, inp.application))
write_section(smk.output.section, "canonical", "From spikes to joint angles: filter, walking networks, Canonical application",
              *section_parts(filt, nets, app, smk.config, inp))
log(f"wrote {smk.output.section}")
