"""Rule canonical_application: stage-1 oscillators + stage-2 neurons (p = canonical.phase_deg, 90 deg) in the Canonical network.

For every configured frequency the network is simulated once and its spikes are turned
into angles twice: with the table15 filters and with filters tuned on these spikes
(`cpg.protocols.canonical.application_at`, `cpg.protocols.filter_tuning`: ripple-free, every
joint lagging its command wave like the hip does with table15's hip filter). `canonical.filters`
picks the set written to <f>hz.csv (canonical.output_periods periods at the servo tick, both
legs), the GIFs and recordings; the summary holds both sets' checks, the tuned parameters and
the spike-level diagnostics. All but the figures and GIFs: cpg.protocols.canonical_runs.canonical_application.
"""

import json
from pathlib import Path

from cpg.pipeline import setup
from cpg.plots.angles import animate_gait, plot_application, plot_filter_comparison
from cpg.protocols.canonical_runs import CanonicalSettings, canonical_application

smk = snakemake  # noqa: F821
log = setup(smk)
settings, inp, out = CanonicalSettings.from_config(smk.config), smk.input, Path(smk.output.directory)
app = canonical_application(settings, smk.config, inp.stage1, inp.stage2, inp.filters_table, smk.output.csv, out, log)
for f, (time_s, pose) in app.gifs.items():
    animate_gait(time_s, pose, out / f"walk_{f:g}hz.gif", f"Canonical, {f:g} Hz ({settings.filters} filters)", settings.gif_fps)
plot_application(app.curves[settings.filters], smk.output.figure)
plot_filter_comparison(app.curves, smk.output.comparison_figure)
with open(smk.output.summary, "w") as fh:
    json.dump(app.summary, fh, indent=2)
