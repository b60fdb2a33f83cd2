"""Rule canonical_filter_design: Figures 30-34 and the ripple with and without A, B
(the computation: cpg.protocols.canonical_filter_design)."""

import json

from cpg.pipeline import setup
from cpg.plots.angles import plot_filter_design
from cpg.protocols.canonical_filter_design import filter_design
from cpg.protocols.half_centre import table07_network

smk = snakemake  # noqa: F821
log = setup(smk)
# the half-centre runs with the integrator the half-centre stage shows (half_centre.integrators[0])
net = table07_network(smk.input.table07, smk.config["half_centre"]["integrators"][0])
d = filter_design(net, smk.config["canonical"]["filter_demo"], smk.config["controller"]["servo_tick_s"], log)
plot_filter_design(d.t, d.signal, d.freqs, d.psd, d.fc1, d.angles, d.window, smk.output.figure)
with open(smk.output.summary, "w") as fh:
    json.dump(d.summary, fh, indent=2)
