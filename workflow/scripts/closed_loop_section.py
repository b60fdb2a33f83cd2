"""Rule closed_loop: the report section (fitness history, evolved feedback, robustness table, PRC, speed change)."""

import json
from pathlib import Path

import pandas as pd

from cpg.pipeline import setup
from cpg.protocols.closed_loop_report import (drive_rows, history_summary, prc_rows, prc_span, robustness_tables, selection_rows,
                                              term_rows)
from cpg.reporting import figure, html_table, paragraph, write_section

smk = snakemake  # noqa: F821
log = setup(smk)
cfg = smk.config["closed_loop"]
groups = (smk.input.evolved, smk.input.robustness, smk.input.responses, smk.input.ablations)
evolved, robustness, responses, ablations = [[json.loads(Path(p).read_text()) for p in g] for g in groups]
rb = cfg["robustness"]
cells, summary, targets = robustness_tables(robustness, rb["survive_pct"], rb["walk_fraction"])
pd.DataFrame(cells).to_csv(smk.output.robustness, index=False)
parts = [paragraph(smk.params.intro), html_table(pd.DataFrame(history_summary(evolved)), caption="Fitness (standing fraction x distance, m)"),
         *[figure(p, "fitness history") for p in smk.input.history_figures],
         html_table(pd.DataFrame(selection_rows(evolved)), caption="The final choice: candidates judged on the whole scenario set"),
         html_table(pd.DataFrame(term_rows(evolved, cfg)), caption="The evolved feedback and what each input does"),
         html_table(pd.DataFrame(targets), caption="The issue's targets: a push that fells >= 90 % of the open loop; +50 % mass"),
         html_table(pd.DataFrame(summary), caption=f"Robustness, open vs closed loop ({rb['trials']} trials per cell; a cell "
                                                   f"survives at >= {rb['survive_pct']:g} % of its trials; results/closed_loop/robustness.csv)"),
         paragraph(f"Phase response to a {cfg['prc']['push_n_s']:g} N s push at {cfg['prc']['phases']} phases: {prc_span(responses)}."),
         *[figure(p, "phase-response curve") for p in smk.input.prc_figures],
         html_table(pd.DataFrame(prc_rows(responses)), caption="Phase-response curve (+ = advanced)"),
         html_table(pd.DataFrame(drive_rows(responses)), caption="Speed through the drive input: one run stepping through the targets"),
         *[figure(p, "drive -> frequency and the speed change") for p in smk.input.drive_figures],
         *[figure(p, f"the same push, {p.split('/')[-2]}: {'open' if 'open' in p else 'closed'} loop", width="400px") for p in smk.input.videos]]
if ablations:
    parts += [html_table(pd.DataFrame(history_summary(ablations)), caption="Ablation, NOT ON THE REDBOT: the GA with a body-pitch sensor"),
              html_table(pd.DataFrame(term_rows(ablations, cfg)), caption="Ablation: the evolved feedback with the pitch sensor"),
              *[figure(p, "ablation fitness history (body-pitch sensor, not on the RedBot)") for p in smk.input.ablation_figures]]
write_section(smk.output.section, "closed_loop", "Closed loop: a spiking CPG that feels the ground", *parts)
log(f"section written: {len(evolved)} evolved, {len(cells)} robustness cells")
