"""The combined two-leg controller as the pipeline builds and runs it (rule human_controller): one
controller file from the hip and knee records, run tick by tick, its playback table (one period
from the start-up state), its start-up measure and its design checks; and the job times the
section reports beside the statistics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from cpg.model.controller import Controller
from cpg.pipeline import job_seconds
from cpg.protocols.controller_design import Limits, StartupMeasure, measure_startup, ticks_after, warm_start_ticks
from cpg.protocols.human.combined import combined_controller
from cpg.protocols.human.network import JOINTS, HalfCentre
from cpg.protocols.human.records import controller_from_record
from cpg.protocols.human.results import CombinedDesign, combined_design
from cpg.protocols.human.targets import Target
from cpg.sim.backends import make_instance


@dataclass(frozen=True)
class CombinedRun:
    """The combined controller, its run over `periods` periods, the written tables and the checks."""

    ctl: Controller
    run: Any  # cpg.sim.instance.Run
    table: dict
    playback: dict
    n_play: int
    startup: StartupMeasure
    combined: CombinedDesign
    periods: int
    tick_s: float


def combined_run(hco: HalfCentre, records: Mapping[str, Mapping], targets: Mapping[str, Target], cfg: Mapping,
                 ccfg: Mapping, log: Callable[[str], None]) -> CombinedRun:
    """Build the combined controller (config sections human and controller) and run it on numba."""
    period = 1.0 / hco.frequency_hz
    tick, periods = float(ccfg["servo_tick_s"]), int(cfg["combined"]["periods"])
    ctl = combined_controller(hco, [controller_from_record(records[j]) for j in JOINTS], Limits.from_config(ccfg), tick,
                              warm_start_ticks(ccfg, period), provenance={"stage": "human_controller", "seed": int(cfg["seed"])})
    run = make_instance(ctl, "numba").run(ticks_after(periods * period, tick), traces=True)
    table = run.table(ctl.joint_names)
    n_play = int(round(period / tick))  # one period of ticks from the start-up state, for table playback
    startup = measure_startup(ctl, run.n_ticks)
    log(f"start-up: cold start clamps {startup.cold_clamped}, leaves the range until {startup.cold_settling_s:.2f} s; "
        f"warm start clamps {startup.warm_clamped}")
    combined = combined_design(ctl, targets, period, periods)  # from rest, every update: left-leg MSE, right leg's shift
    log(f"combined: {ctl.network.n} neurons; left-vs-right-shifted max deviation {combined.legs.deviation_deg} "
        f"(last period {combined.legs.last_period_deviation_deg}); left-leg MSE {combined.left_mse}")
    return CombinedRun(ctl, run, table, {k: v[:n_play] for k, v in table.items()}, n_play, startup, combined, periods, tick)


def job_times(evolve_job_times: Sequence[str | Path], seed_job_times: Sequence[str | Path], stats):
    """(joint -> seconds of its evolve job, the statistics table with each seed job's wall time or None)."""
    evolve_s = {Path(p).stem: job_seconds(p) for p in evolve_job_times}
    if stats is not None:  # seed job times beside the results: <joint>_seed<seed>.tsv
        seed_s = {Path(p).stem: job_seconds(p) for p in seed_job_times}
        stats["wall_time_s"] = [seed_s[f"{j}_seed{s}"] for j, s in zip(stats["joint"], stats["seed"])]
    return evolve_s, stats
