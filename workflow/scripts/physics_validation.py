"""Rule physics_validation: the model against the thesis' hardware observations, both readings of the pole."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.physics import Commands, Simulator
from cpg.physics.disturbance import overall_survival_pct
from cpg.physics.evaluate import evaluate_commands, json_ready, settings_from_config, summary
from cpg.physics.metrics import commanded_swing
from cpg.physics.recording import record_physics
from cpg.physics.validation import dspic_commands, knee_fault_effect, miscaled, playback_commands, validation_rows
from cpg.pipeline import setup
from cpg.plots.physics import plot_knee_fault
from cpg.record import run_metadata
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
val = cfg["validation"]
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
out_dir = Path(smk.output.recordings)
out_dir.mkdir(parents=True, exist_ok=True)
summaries = [json.loads(Path(p).read_text()) for p in smk.input.summaries]
disturbances = {(d["gait"], d["pitch"]): d for d in (json.loads(Path(p).read_text()) for p in smk.input.disturbances)}

dspic = dspic_commands(smk.params.dspic, val["duration_s"], val["dspic"]["frame_s"])
f_dspic = float(val["dspic"]["frequency_hz"])
playback, f_human = playback_commands(smk.input.playback, val["duration_s"])
n_fault = int(round(val["knee_fault"]["duration_s"] / dspic.tick_s))
fault = val["knee_fault"]
faulty = miscaled(Commands(dspic.angles_deg[:n_fault], dspic.tick_s, dspic.t0_s), fault["joint"], fault["commanded_deg"],
                  fault["reached_deg"])

runs, pushes, figures = {}, {}, {}
for pitch in smk.params.readings:
    base = settings_from_config(cfg, pitch=pitch)
    dspic_sim = Simulator(geo, servos, replace(base, pwm_period_s=val["dspic"]["frame_s"]))
    for key, sim, commands, f in (("dspic", dspic_sim, dspic, f_dspic), ("playback", Simulator(geo, servos, base), playback, f_human)):
        run = evaluate_commands(sim, commands, f, geo, servos, cfg)
        runs[f"{key}_{pitch}"] = summary(run, key, f, pitch)
        m = run.metrics
        log(f"{key} {pitch}: fell {m['fell_at_s']}, {m['speed_m_s']:.3f} m/s, slip {m['slip_per_m']:.2f}, flight "
            f"{100 * m['flight']:.1f} % (need {100 * m['flight_need']:.1f}), verdict {run.verdict['failed']}")
        meta = run_metadata("physics", smk.config, None, {"gait": key, "frequency_hz": f, "pitch": pitch}, source="physics")
        record_physics(run.trajectory, out_dir / f"{key}_{pitch}.mcap", out_dir / f"{key}_{pitch}.rrd", meta)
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
    meta = run_metadata("physics", smk.config, None, {"gait": "knee_fault", "frequency_hz": f_dspic, "pitch": pitch},
                        source="physics")
    record_physics(fault_run.trajectory, out_dir / f"knee_fault_{pitch}.mcap", out_dir / f"knee_fault_{pitch}.rrd", meta)
    figures[pitch] = (fault_run.trajectory, correct)
    d = disturbances.get(("human_combined", pitch)) or next((v for (g, p), v in sorted(disturbances.items()) if p == pitch), None)
    if d is not None:
        push_rows = [r for r in d["rows"] if r["kind"] == "push"]
        smallest = min(abs(r["value"]) for r in push_rows) if push_rows else float("nan")
        small = [r for r in push_rows if abs(r["value"]) == smallest]
        pushes[pitch] = {"gait": d["gait"], "nominal_fell": d["rows"][0]["fell_at_s"] is not None,
                         "smallest_n_s": smallest, "smallest_survival_pct": 100 * float(np.mean([r["survived"] for r in small])),
                         "survival_pct": 100 * float(np.mean([r["survived"] for r in push_rows])),
                         "all_scenarios_survival_pct": overall_survival_pct(d["rows"]),
                         "ladders": {g: v["ladder"] for (g, q), v in sorted(disturbances.items()) if q == pitch and "ladder" in v}}

rows = validation_rows(summaries, runs, pushes, cfg["verdict"]["max_flight_excess_pp"])
pd.DataFrame(rows).to_csv(smk.output.table, index=False)
Path(smk.output.result).write_text(json.dumps(json_ready({"rows": rows, "runs": runs, "pushes": pushes}), indent=1))
plot_knee_fault(figures, fault, smk.output.figure, start_s=dspic.t0_s + cfg["settle_s"] + 2.0, seconds=4.0)
log(f"{len(rows)} validation rows")
