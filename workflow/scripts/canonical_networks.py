"""Rule canonical_networks: the thesis' 1.5 Hz networks (tables 08, 09), Figures 36, 38, 41.

Per network: the numeric checks, a figure, a generated wiring diagram, a GIF of one
period, the network file (with its joint mapping in meta) and MCAP + .rrd recordings;
all but the figures and GIFs are cpg.protocols.canonical_runs.thesis_networks.
"""

import json
from pathlib import Path

from cpg.pipeline import setup
from cpg.plots.angles import animate_gait, plot_network_angles, plot_wiring
from cpg.protocols.canonical_runs import CanonicalSettings, thesis_networks

smk = snakemake  # noqa: F821
log = setup(smk)
out = Path(smk.output.directory)
settings = CanonicalSettings.from_config(smk.config)
runs, labels = thesis_networks(settings, smk.config, out, log)
for name, r in runs.items():
    start = r.result["window_start_s"]
    plot_network_angles(r.run, r.top.network.names, (start, start + 2 / r.result["frequency_hz"]),
                        f"{name} at 1.5 Hz (table0{8 if '2' not in name else 9})", out / f"fig_{name}.png")
    plot_wiring(r.top, out / f"wiring_{name}.png", labels)
    animate_gait(r.played.time_s, r.pose, out / f"walk_{name}.gif", name, settings.gif_fps)
with open(smk.output.summary, "w") as fh:
    json.dump({name: r.result for name, r in runs.items()}, fh, indent=2)
