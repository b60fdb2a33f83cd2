"""Statistics mode of the human-like controller: one row per (joint, seed) run, and its figure."""

import json

import pandas as pd

from cpg.pipeline import setup
from cpg.plots.human import plot_statistics

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
rows = []
for path in smk.input.runs:
    with open(path) as fh:
        rec = json.load(fh)
    final = rec[rec["final"]]
    rows.append({
        "joint": rec["joint"], "seed": rec["seed"],
        "evolved_mse_deg2": rec["evolved"]["mse_deg2"], "evolved_generations": rec["evolved"]["generations"],
        "thesis_protocol_mse_deg2": rec["pruned"]["mse_deg2"], "thesis_protocol_neurons": len(rec["pruned"]["survivors"]),
        "thesis_protocol_survivors": ";".join(rec["pruned"]["survivors"]),
        "final_mse_deg2": final["mse_deg2"], "final_neurons": len(final["survivors"]),
        "final_survivors": ";".join(final["survivors"]),
    })
    log(f"{rec['joint']} seed {rec['seed']}: thesis protocol {rec['pruned']['mse_deg2']:.3f}, final {final['mse_deg2']:.3f} deg^2")
pd.DataFrame(rows).to_csv(smk.output.table, index=False)
thesis = pd.read_csv(smk.input.thesis).set_index("controller")["final_mse_deg2"].to_dict()
plot_statistics(rows, thesis, smk.output.figure)
log("done")
