"""Rule physics: the report section (verdict table, servo margins, glued vs contact torques, friction, search, videos)."""

import json
from pathlib import Path

import pandas as pd

from cpg.physics.evaluate import gait_label
from cpg.physics.report import comparison_rows, friction_rows, glued_rows, search_rows, torque_difference_rows, verdict_rows, what_to_change
from cpg.pipeline import setup
from cpg.reporting import comparison_table, figure, html_table, paragraph, write_section

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["physics"]
summaries = [json.loads(Path(p).read_text()) for p in smk.input.summaries]
sweep = json.loads(Path(smk.input.sweep).read_text())
searches = [json.loads(Path(p).read_text()) for p in smk.input.searches]
verdict = pd.DataFrame(verdict_rows(summaries))
verdict.to_csv(smk.output.verdict, index=False)
m = cfg["model"]
v = cfg["verdict"]
parts = [
    paragraph(f"Every gait's 20 ms commands drive a planar MuJoCo model of the RedBot generated from redbot_geometry.csv "
              f"and table01 (servos at {cfg['supply_v']:g} V) for {cfg['duration_s']:g} s; the first {cfg['settle_s']:g} s "
              f"are not measured. The boom holds the hips (pitch {m['pitch']}), feet are {1000 * m['foot_radius_m']:g} mm "
              f"spheres with friction {m['friction']:g}, servos are position loops (kp {m['kp_hip_nm_per_rad']:g} / "
              f"{m['kp_knee_nm_per_rad']:g} N m/rad hip/knee) clipped at the stall torque, their setpoints slew-limited "
              f"at the no-load speed. 'walks' = no fall and at least {v['min_speed_fraction_of_ideal']:g} of the ideal "
              f"no-slip speed (the glued-foot kinematics' speed); slip within {v['max_slip_per_m']:g} m per metre; "
              f"saturation within {v['max_saturation_pct']:g} % of the time. docs/physics.md has the model and metrics."),
    comparison_table(comparison_rows(summaries)),
    html_table(verdict, caption="Verdict: does each gait walk in the contact simulation?"),
    paragraph(what_to_change(summaries, cfg)),
    html_table(pd.DataFrame(glued_rows(summaries)),
               caption="The thesis' analysis (SPEC 8, stance foot glued, no boom): peak motor torque and joint speed against the servo limits"),
    html_table(pd.DataFrame(torque_difference_rows(summaries)),
               caption="What the thesis ignored: glued-foot motor torque vs the contact simulation's servo torque (20 ms means)"),
    html_table(pd.DataFrame(friction_rows(sweep)), caption=f"Friction sweep for {gait_label(sweep['gait'])} ({sweep['why']})"),
    figure(smk.input.sweep_figure, f"{gait_label(sweep['gait'])}: speed and slip against the friction coefficient"),
]
if searches:
    parts.append(html_table(pd.DataFrame(search_rows(searches)),
                            caption="Beyond the thesis: the physics as GA objective for the Canonical readout vs the kinematic design"))
    parts += [figure(p, "physics GA: best objective per generation", width="480px") for p in smk.input.search_figures]
else:
    parts.append(paragraph("The physics GA (physics.search.enabled) is off in this run; docs/physics.md has its last measurement."))
for gait in smk.params.gaits:
    label = gait_label(gait)
    parts += [figure(f"results/physics/{gait}.gif", f"{label}: contact simulation, playback {cfg['video']['playback']:g}x real time",
                     width=f"{cfg['video']['width']}px"),
              figure(f"results/physics/fig_{gait}_torques.png", f"{label}: torques, velocities and accelerations over one period"),
              figure(f"results/physics/fig_{gait}_run.png", f"{label}: hip path, foot forces, angles and servo torques")]
write_section(smk.output.section, "physics", "Does it walk? Servo torques and a contact simulation", *parts)
log(f"section written: {len(summaries)} gaits, {len(searches)} searches")
