"""Evolve, prune and refine one joint's Figure 54 network (rules human_controller_evolve / _seed)."""

import csv
import json
import time

from cpg.gait import read_cycle
from cpg.model.controller import save_controller
from cpg.protocols.controller_design import Limits, warm_start_ticks
from cpg.protocols.human import (
    evolve_joint, hco_from_config, joint_controller, joint_rng, load_initial_genes, make_target,
    protocol_from_config, run_record, controller_from_record,
)
from cpg.pipeline import setup

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["human"]
joint = smk.wildcards.joint
seed = int(smk.params.seed)

hco = hco_from_config(cfg)
target = make_target(read_cycle(smk.input.cycle), cfg["leg"], joint, float(cfg["frequency_hz"]),
                     float(cfg["sample_spacing_s"]))
log(f"{joint}: {target.n} target samples over {target.period_s:.4f} s, range {target.range_deg[0]:.2f} .. "
    f"{target.range_deg[1]:.2f} deg; seed {seed}")
initial = load_initial_genes(cfg["initial_genes"], cfg["initial_column"])
start = time.perf_counter()
run = evolve_joint(hco, target, initial, protocol_from_config(cfg, joint), joint_rng(seed, joint), log)
record = run_record(run, target, seed)  # results only (same config, same bytes); the job's time is its benchmark file
log(f"{joint}: thesis protocol MSE {run.pruned.mse:.3f} deg^2 with {len(run.pruned.survivors)} neurons; "
    f"final MSE {run.final.mse:.3f} deg^2 with {', '.join(run.final.survivors)}; {time.perf_counter() - start:.1f} s")

with open(smk.output.run, "w") as fh:
    json.dump(record, fh, indent=1)
if "network" in smk.output.keys():
    ccfg = smk.config["controller"]
    for stage, path in ((None, smk.output.network), ("pruned", smk.output.thesis_network)):
        ctl = joint_controller(hco, controller_from_record(record, stage), Limits.from_config(ccfg),
                               float(ccfg["servo_tick_s"]), warm_start_ticks(ccfg, target.period_s), cfg["leg"],
                               provenance={"stage": "human_controller", "joint": joint, "seed": seed,
                                           "protocol": stage or record["final"]})
        save_controller(ctl, path)
    with open(smk.output.history, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(run.history[0]))
        writer.writeheader()
        writer.writerows(run.history)
log("done")
