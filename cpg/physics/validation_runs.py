"""The runs of rule physics_validation (docs/physics.md, "Validation"): the model against the thesis' hardware
observations in both readings of the pole. Per reading: the dsPIC-style frames of a Canonical network and the human
controller's playback table run and recorded, the knee transfer fault (Figure 45) run beside the correct commands and
recorded, and the disturbance runs' push summary; `cpg.physics.validation.validation_rows` turns them into the table.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from cpg.physics.disturbance import overall_survival_pct
from cpg.physics.evaluate import evaluate_commands, settings_from_config, summary
from cpg.physics.metrics import commanded_swing
from cpg.physics.recording import record_physics
from cpg.physics.simulate import Commands, Simulator
from cpg.physics.validation import dspic_commands, knee_fault_effect, miscaled, playback_commands
from cpg.record import run_metadata

Log = Callable[[str], None]


@dataclass(frozen=True)
class ValidationRuns:
    """The runs' summaries (by "<run>_<pitch>"), the push summaries (by pitch), the knee-fault figure's
    (faulty, correct) trajectories (by pitch) and the dsPIC commands' start time."""

    runs: dict[str, Any]
    pushes: dict[str, Any]
    figures: dict[str, tuple[Any, Any]]
    t0_s: float


def push_summary(disturbances: Mapping[tuple[str, str], Mapping], pitch: str) -> dict | None:
    """The validation's disturbance figures for one reading: the human controller's pushes (else the first gait's)."""
    d = disturbances.get(("human_combined", pitch)) or next((v for (g, p), v in sorted(disturbances.items()) if p == pitch), None)
    if d is None:
        return None
    push_rows = [r for r in d["rows"] if r["kind"] == "push"]
    smallest = min(abs(r["value"]) for r in push_rows) if push_rows else float("nan")
    small = [r for r in push_rows if abs(r["value"]) == smallest]
    return {"gait": d["gait"], "nominal_fell": d["rows"][0]["fell_at_s"] is not None,
            "smallest_n_s": smallest, "smallest_survival_pct": 100 * float(np.mean([r["survived"] for r in small])),
            "survival_pct": 100 * float(np.mean([r["survived"] for r in push_rows])),
            "all_scenarios_survival_pct": overall_survival_pct(d["rows"]),
            "ladders": {g: v["ladder"] for (g, q), v in sorted(disturbances.items()) if q == pitch and "ladder" in v}}


def validation_runs(config: Mapping, geo, servos, dspic_controller: str, playback_table: str,
                    disturbances: Mapping[tuple[str, str], Mapping], readings: Sequence[str], recordings: Path, log: Log) -> ValidationRuns:
    """Every run of the validation (config: the pipeline config), each recorded in `recordings` (MCAP + .rrd)."""
    cfg = config["physics"]
    val = cfg["validation"]
    recordings.mkdir(parents=True, exist_ok=True)
    dspic = dspic_commands(dspic_controller, val["duration_s"], val["dspic"]["frame_s"])
    f_dspic = float(val["dspic"]["frequency_hz"])
    playback, f_human = playback_commands(playback_table, val["duration_s"])
    n_fault = int(round(val["knee_fault"]["duration_s"] / dspic.tick_s))
    fault = val["knee_fault"]
    faulty = miscaled(Commands(dspic.angles_deg[:n_fault], dspic.tick_s, dspic.t0_s), fault["joint"], fault["commanded_deg"],
                      fault["reached_deg"])

    runs, pushes, figures = {}, {}, {}
    for pitch in readings:
        base = settings_from_config(cfg, pitch=pitch)
        dspic_sim = Simulator(geo, servos, replace(base, pwm_period_s=val["dspic"]["frame_s"]))
        for key, sim, commands, f in (("dspic", dspic_sim, dspic, f_dspic), ("playback", Simulator(geo, servos, base), playback, f_human)):
            run = evaluate_commands(sim, commands, f, geo, servos, cfg)
            runs[f"{key}_{pitch}"] = summary(run, key, f, pitch)
            m = run.metrics
            log(f"{key} {pitch}: fell {m['fell_at_s']}, {m['speed_m_s']:.3f} m/s, slip {m['slip_per_m']:.2f}, flight "
                f"{100 * m['flight']:.1f} % (need {100 * m['flight_need']:.1f}), verdict {run.verdict['failed']}")
            meta = run_metadata("physics", config, None, {"gait": key, "frequency_hz": f, "pitch": pitch}, source="physics")
            record_physics(run.trajectory, recordings / f"{key}_{pitch}.mcap", recordings / f"{key}_{pitch}.rrd", meta)
            if key == "dspic":
                correct = run.trajectory
        fault_run = evaluate_commands(dspic_sim, faulty, f_dspic, geo, servos, cfg)
        steps = fault_run.trajectory.steps_per_tick
        swing = np.repeat(commanded_swing(Commands(dspic.angles_deg[:n_fault], dspic.tick_s), geo,
                                          cfg["verdict"]["swing_clearance_m"]), steps, axis=0)
        effect = knee_fault_effect(fault_run.trajectory, correct, swing, period_s=1.0 / f_dspic, settle_s=cfg["settle_s"],
                                   debounce_s=cfg["verdict"]["debounce_s"])
        runs[f"knee_fault_{pitch}"] = {**summary(fault_run, "knee_fault", f_dspic, pitch), "effect": effect}
        log(f"knee fault {pitch}: {effect}")
        meta = run_metadata("physics", config, None, {"gait": "knee_fault", "frequency_hz": f_dspic, "pitch": pitch},
                            source="physics")
        record_physics(fault_run.trajectory, recordings / f"knee_fault_{pitch}.mcap", recordings / f"knee_fault_{pitch}.rrd", meta)
        figures[pitch] = (fault_run.trajectory, correct)
        push = push_summary(disturbances, pitch)
        if push is not None:
            pushes[pitch] = push
    return ValidationRuns(runs, pushes, figures, dspic.t0_s)
