# Spiking CPG for the RedBot biped: the whole reproduction, stage by stage.
#   snakemake --cores 2          everything (what `make pipeline` runs)
#   snakemake -n                 list the jobs
#   snakemake <rule> --cores 2   one stage and what it needs, e.g. `snakemake half_centre`
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/gait_ingest.smk"
include: "workflow/rules/half_centre.smk"
include: "workflow/rules/stage1_frequency.smk"
include: "workflow/rules/stage2_phase.smk"
include: "workflow/rules/canonical.smk"
include: "workflow/rules/human_controller.smk"
include: "workflow/rules/controller.smk"
include: "workflow/rules/physics.smk"
include: "workflow/rules/closed_loop.smk"
include: "workflow/rules/firmware.smk"
include: "workflow/rules/hardware.smk"
include: "workflow/rules/report.smk"


rule all:
    """Every stage's results and the report (the default target)."""
    default_target: True
    input:
        STAGE_TARGETS,
        REPORT_HTML,
