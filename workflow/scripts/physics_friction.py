"""Rule physics_friction: the best gait of the verdict table at each friction of physics.friction_sweep."""

import json
from pathlib import Path

from cpg.physics import Simulator
from cpg.physics.evaluate import best_gait, json_ready, evaluate_commands, gait_label, settings_from_config
from cpg.physics.gaits import load_gait
from cpg.pipeline import setup
from cpg.plots.physics import plot_friction_sweep
from cpg.robot import load_geometry, load_servos

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
summaries = [json.loads(Path(p).read_text()) for p in smk.input.summaries]
best = best_gait(summaries)
gait = smk.params.gaits[best["gait"]]
geo = load_geometry(smk.input.geometry)
servos = load_servos(smk.input.servos, cfg["supply_v"])
commands = load_gait(cfg["commands"], gait["path"], gait["frequency_hz"], cfg["duration_s"])
rows = []
for mu in cfg["friction_sweep"]:
    sim = Simulator(geo, servos, settings_from_config(cfg, friction=float(mu)))
    run = evaluate_commands(sim, commands, gait["frequency_hz"], geo, servos, cfg)
    m = run.metrics
    rows.append({"friction": float(mu), "speed_m_s": m["speed_m_s"], "ideal_speed_m_s": m["ideal_speed_m_s"],
                 "slip_per_m": m["slip_per_m"], "flight": m["support"]["flight"], "fell": m["fell"],
                 "saturation_pct": m["saturation_pct"], "walks": run.verdict["walks"], "slip_ok": run.verdict["slip_ok"]})
    log(f"mu {mu:g}: {rows[-1]}")
Path(smk.output.sweep).write_text(json.dumps(json_ready({"gait": best["gait"], "why": best["why"], "rows": rows}), indent=1))
plot_friction_sweep(rows, gait_label(best["gait"]), smk.output.figure)
