"""One joint's evolution job (rules human_controller_evolve and human_controller_seed, thesis 15.2): evolve, prune
and refine the Figure 54 network against the human joint, write its run record and, for the reported seed, its two
controller files (the final protocol and the thesis' pruned one) and the best-fitness history."""

from __future__ import annotations

import csv
import json
import time
from typing import Any, Callable, Mapping

from cpg.gait import read_cycle
from cpg.model.controller import save_controller
from cpg.protocols.human.combined import joint_controller
from cpg.protocols.human.evolve import evolve_joint, joint_rng, protocol_from_config
from cpg.protocols.human.records import controller_from_record, run_record
from cpg.protocols.human.settings import HumanSettings


def evolve_job(config: Mapping[str, Any], joint: str, seed: int, cycle: str, out: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Evolve `joint` with `seed` against the gait cycle file `cycle`; write `out["run"]` and, when `out` names them,
    `out["network"]`, `out["thesis_network"]` and `out["history"]`."""
    cfg, s = config["human"], HumanSettings.from_config(config)
    hco = s.hco
    target = s.target(read_cycle(cycle), joint)
    log(f"{joint}: {target.n} target samples over {target.period_s:.4f} s, range {target.range_deg[0]:.2f} .. "
        f"{target.range_deg[1]:.2f} deg; seed {seed}")
    start = time.perf_counter()
    run = evolve_joint(hco, target, s.initial, protocol_from_config(cfg, joint), joint_rng(seed, joint), log)
    record = run_record(run, target, seed)  # results only (same config, same bytes); the job's time is its benchmark file
    log(f"{joint}: thesis protocol MSE {run.pruned.mse:.3f} deg^2 with {len(run.pruned.survivors)} neurons; "
        f"final MSE {run.final.mse:.3f} deg^2 with {', '.join(run.final.survivors)}; {time.perf_counter() - start:.1f} s")

    with open(out["run"], "w") as fh:
        json.dump(record, fh, indent=1)
    if "network" not in out.keys():
        return
    for stage, path in ((None, out["network"]), ("pruned", out["thesis_network"])):
        ctl = joint_controller(hco, controller_from_record(record, stage), s.limits,
                               s.servo_tick_s, s.warm_start_ticks(target.period_s), s.leg,
                               provenance={"stage": "human_controller", "joint": joint, "seed": seed,
                                           "protocol": stage or record["final"]})
        save_controller(ctl, path)
    with open(out["history"], "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(run.history[0]))
        writer.writeheader()
        writer.writerows(run.history)
