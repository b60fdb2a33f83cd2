"""The physics stage's section rule (rule physics): the validation against the thesis' observations, the verdict in
both readings of the pole, the disturbance baseline and push ladder, the sensitivity, the glued-foot margins, the
videos; verdict.csv, disturbance.csv, push_ladder.csv and the report section (its rows: `cpg.physics.report`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

import pandas as pd

from cpg.physics.evaluate import gait_label
from cpg.physics.report import comparison_rows, disturbance_rows, glued_rows, ladder_rows, search_rows, torque_difference_rows, verdict_rows, what_to_change
from cpg.plots.physics import plot_push_ladder
from cpg.reporting import comparison_table, figure, html_table, paragraph, write_section


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write the rule's outputs `out` (verdict, disturbance, ladder, ladder_figure, section) from its inputs `inp`
    (summaries, disturbances, validation, sensitivity, searches and the runs' videos and figures beside the
    summaries) and the pipeline config's `physics` section."""
    cfg = config["physics"]
    summaries = [json.loads(Path(p).read_text()) for p in inp["summaries"]]
    disturbances = [json.loads(Path(p).read_text()) for p in inp["disturbances"]]
    validation = json.loads(Path(inp["validation"]).read_text())
    sensitivity = pd.read_csv(inp["sensitivity"])
    searches = [json.loads(Path(p).read_text()) for p in inp["searches"]]
    verdict = pd.DataFrame(verdict_rows(summaries))
    verdict.to_csv(out["verdict"], index=False)
    baseline = pd.DataFrame(disturbance_rows(disturbances))
    baseline.to_csv(out["disturbance"], index=False)
    ladder = pd.DataFrame(ladder_rows(disturbances))
    ladder.to_csv(out["ladder"], index=False)
    plot_push_ladder({f"{gait_label(d['gait'])}, {d['pitch']}": {"pitch": d["pitch"], "ladder": d["ladder"]} for d in disturbances},
                     out["ladder_figure"])
    m, v, d = cfg["model"], cfg["verdict"], cfg["disturbance"]
    first = summaries[0]["pitch"] if summaries else "locked"
    parts = [
        paragraph(f"Every gait's 20 ms commands drive a MuJoCo model of the RedBot on its pole (docs/physics.md): the torso "
                  f"(hip section) and the servo cases as rigid bodies with mass, a {m['pole_length_m']:g} m, "
                  f"{1000 * m['pole_mass_kg']:g} g pole pivoting at its far end (the robot walks on a circle), stump feet "
                  f"{1000 * m['foot_length_m']:g} x {1000 * m['foot_width_m']:g} mm, friction {m['friction']:g}, hobby servos "
                  f"(position loop with {m['deadband_deg']:g} deg deadband and {m['gear_play_deg']:g} deg gear play, torque on "
                  f"table01's torque-speed line at {cfg['supply_v']:g} V, setpoint refreshed every "
                  f"{1000 * m['pwm_period_s']:g} ms). Two readings of the pole's attachment: pitch locked (the pole holds the "
                  f"hips) and pitch free (the robot turns about the pole's long axis). 'walks' = at least {v['min_strides']:g} "
                  f"strides, no fall, alternating steps (each foot landing {v['landings_per_period'][0]:g}-"
                  f"{v['landings_per_period'][1]:g} times per period, >= {100 * v['min_alternating_share']:g} % of landings "
                  f"alternating), flight no more than the commands' glued-kinematics need + {v['max_flight_excess_pp']:g} pp, "
                  f"speed within {v['speed_fraction'][0]:g}-{v['speed_fraction'][1]:g} of the no-slip speed."),
        comparison_table(comparison_rows(summaries)),
        html_table(pd.DataFrame(validation["rows"]), caption="Validation: the thesis' observations of the real RedBot against the model"),
        figure(inp["knee_fault"], "The knee transfer fault (Figure 45) in the model: faulty vs correct right knee"),
        html_table(verdict, caption="Verdict: does each gait walk? (both readings of the pole)"),
        paragraph(what_to_change(summaries)),
        html_table(baseline, caption=f"Disturbance baseline, open loop (scenarios of {d['push_after_s']:g} s + "
                                     f"{d['push_strides'] + 1} periods + {d['after_push_s']:g} s, pushes at {d['push_phases']} "
                                     f"phases; cpg/physics/disturbance.py): survival %"),
        html_table(ladder, caption="Push ladder, open loop: per gait, reading and direction the smallest impulse felling >= 90 % of "
                                   "the phases (fell90; '> cap': none up to the cap), the same counting a whole airborne period "
                                   "as lost footing, and the largest impulse survived at each phase"),
        figure(out["ladder_figure"], "Push ladder: survival over the 8 phases against the impulse, per gait and direction"),
        html_table(sensitivity, caption=f"Sensitivity: each assumed parameter at {', '.join(f'{x:g}' for x in cfg['sensitivity']['factors'])}x "
                                        f"({gait_label(cfg['sensitivity']['gait'])}, pitch {cfg['sensitivity']['pitch']}, "
                                        f"{cfg['sensitivity']['duration_s']:g} s runs: too short for the stride count)"),
        html_table(pd.DataFrame(glued_rows([s for s in summaries if s["pitch"] == first])),
                   caption="The thesis' analysis (stance foot glued, no pole): peak motor torque and joint speed against the servo limits"),
        html_table(pd.DataFrame(torque_difference_rows(summaries)),
                   caption="What the thesis ignored: glued-foot motor torque vs the contact simulation's servo torque (20 ms means)"),
    ]
    if searches:
        parts.append(html_table(pd.DataFrame(search_rows(searches)),
                                caption="Beyond the thesis: the physics as GA objective for the Canonical readout vs the kinematic design"))
        parts += [figure(p, "physics GA: best objective per generation", width="480px") for p in inp["search_figures"]]
    else:
        parts.append(paragraph("The physics GA (physics.search.enabled) is off in this run."))
    for summary_path in inp["summaries"]:  # one per physics run, in the rule's order (PHYSICS_RUNS)
        run = Path(summary_path).stem
        gait, pitch = run.rsplit("_", 1)
        label = f"{gait_label(gait)}, pitch {pitch}"
        parts += [figure(f"{Path(summary_path).parent}/{run}.gif", f"{label}: playback {cfg['video']['playback']:g}x real time",
                         width=f"{cfg['video']['width']}px"),
                  figure(f"{Path(summary_path).parent}/fig_{run}_torques.png", f"{label}: torques, velocities and accelerations over one period"),
                  figure(f"{Path(summary_path).parent}/fig_{run}_run.png", f"{label}: path, hip height, pitch, foot forces, angles, torques, contacts")]
    write_section(out["section"], "physics", "Does it walk? The RedBot on its pole in MuJoCo", *parts)
    log(f"section written: {len(summaries)} runs, {len(searches)} searches")
