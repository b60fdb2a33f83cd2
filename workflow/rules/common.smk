# Shared by all rule files (config validation, reproducible timestamps, target lists).
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from cpg.errors import UserError
from cpg.protocols.config import check_pipeline_config

# Before any job is planned (so `snakemake -n` refuses what the run would): re-read the config
# files strictly, merge them in Snakemake's order, check schema and cross-field rules; messages
# name config/config.yaml, the --configfile path or --config, whichever gave the bad value.
try:
    _checked = check_pipeline_config("config/config.yaml", workflow.config_settings.configfiles, workflow.config_settings.config)
except UserError as exc:
    raise WorkflowError(str(exc)) from None
config.clear()
config.update(_checked)  # the strict reading (1e-9 is a number, as YAML 1.2 and JSON say)


def _check_gait_inputs():
    """The raw gait data are inputs of the first job: damaged rows or a time gap stop the plan, in one line."""
    from cpg.gait import ingest_gait

    cfg = config["gait"]
    if os.path.exists(cfg["series"]) and os.path.exists(cfg["events"]):
        ingest_gait(cfg["series"], cfg["events"], reference_leg=cfg["reference_leg"], hip_angle=cfg["hip_angle"], samples_per_cycle=cfg["samples_per_cycle"])


try:
    _check_gait_inputs()
except UserError as exc:
    raise WorkflowError(str(exc)) from None


def _commit_time():
    """The checkout's commit time: recordings made at one commit carry one start time."""
    try:
        out = subprocess.run(["git", "log", "-1", "--format=%ct"], capture_output=True, text=True, check=True)
        return out.stdout.strip() or "0"
    except (OSError, subprocess.CalledProcessError):
        return "0"


# MCAP recordings are byte-identical for identical runs when this is fixed (see docs/recordings.md).
os.environ.setdefault("SOURCE_DATE_EPOCH", _commit_time())
# One id per Snakemake invocation: every job also keeps its log under logs/runs/<id>/ (cpg.pipeline),
# so the next run does not overwrite it.
os.environ.setdefault("CPG_RUN_ID", time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + f"-{os.getpid()}")

# Scheduling (higher runs first among the jobs that are ready). On a few cores the order decides the
# wall time: the gait cycle gates the human-controller runs, stage 1 gates the stage-2 sweeps, which
# gate the Canonical application (the longest single job); among the rest, long chains go first so
# no core is left alone with one at the end. Issue 14: in Snakemake's own order the stage-1 sweep
# started after 150 s of a 235 s run.
PRIORITY = {
    "gait_ingest": 50,
    "stage1_frequency_sweep": 40,
    "stage2_phase_sweep": 30,
    "canonical_application": 20,
    "human_controller_evolve": 20,
    "long": 10,  # knee seeds (up to a minute), the 1.5 Hz networks
    "stage2_phase_seed": 5,  # ten short jobs ahead of the stage-2 section (25 s)
}

# Final outputs of every stage; each rule file appends its own, `rule all` asks for them.
STAGE_TARGETS = []
# Report fragments in report order; each stage file appends its section.html.
REPORT_SECTIONS = []
REPORT_HTML = "results/report/index.html"


def depend_on(path, directory):
    """What a job needs for `path`: a file inside a directory output is matched by no rule, so the directory."""
    return str(directory) if Path(path).is_relative_to(directory) else path


def closed_loop_base(wildcards):
    """The closed-loop jobs' inputs: the base gait's controller (physics.smk's PHYSICS_GAITS) and the robot's tables."""
    return {
        "base": PHYSICS_GAITS[wildcards.base][0],
        "geometry": PHYS_CFG["geometry"],
        "servos": PHYS_CFG["servos"],
    }


def settings(*sections):
    """The named config sections (all of them when none is named) as canonical JSON.

    Rules pass this as a param, so that changing a target or seed in the config reruns
    exactly the rules that read it (Snakemake's `params` rerun trigger).
    """
    chosen = {name: _without_seed_counts(config[name]) for name in (sections or sorted(config))}
    return json.dumps(chosen, sort_keys=True)


def _without_seed_counts(section):
    """A section less its statistics_seeds: how many seeds run is not what any one job computes.

    The jobs that depend on the seed list see it through their inputs (the per-seed files), so
    growing a statistics run from 10 to 100 seeds keeps every finished seed, sweep and stage.
    """
    if not isinstance(section, dict):
        return section
    return {key: value for key, value in section.items() if key != "statistics_seeds"}


def section_order(path):
    """Sort report fragments by the order named in config["report"]["sections"]."""
    stage = path.split("/")[1]
    order = config["report"]["sections"]
    return order.index(stage) if stage in order else len(order)


# Input functions of the stage rules (kept here, out of the rule files).


def stage1_statistics_input(wildcards):
    if config["stage1"]["statistics_seeds"] == 0:
        return {}
    out = rules.stage2_phase_statistics.output
    return {"statistics": out.stage1, "runs": out.stage1_runs}


def stage2_statistics_input(wildcards):
    if config["stage1"]["statistics_seeds"] == 0:
        return {}
    out = rules.stage2_phase_statistics.output
    return {"statistics": out.stage2, "runs": out.stage2_runs}


def canonical_stage_tables(wildcards):
    """The application's stage-1/2 parameters: this project's GA results, or the printed tables."""
    cfg = config["canonical"]
    if cfg["source"] == "thesis":
        return {"stage1": cfg["thesis_stage1_table"], "stage2": cfg["thesis_stage2_table"]}
    return {"stage1": cfg["stage1_table"], "stage2": cfg["stage2_table"]}


def human_inputs(wildcards=None):
    """The gait cycle, the starting genes and the half-centre's source table (table07 or stage 1)."""
    cfg = config["human"]
    inputs = {"cycle": cfg["cycle"], "initial_genes": cfg["initial_genes"]}
    if cfg["hco"] == "stage1":
        inputs["stage1"] = cfg["stage1_table"]
    else:
        inputs["hco_table07"] = cfg["hco_table07"]
    return inputs


def physics_gaits():
    """Gait name -> (what the rule waits for, the file it reads, frequency in Hz).

    physics.commands: "controller" runs each controller file tick by tick (docs/controller.md),
    "csv" repeats the last period of its 20 ms command table.
    """
    controller = config["physics"]["commands"] == "controller"
    gaits = {}
    if config["physics"]["canonical"]:
        csvs = rules.canonical_application.output.csv  # one per canonical.frequencies_hz, in that order
        for f, csv in zip(config["canonical"]["frequencies_hz"], csvs, strict=True):
            if controller:
                directory = str(rules.canonical_application.output.directory)
                gaits[f"canonical_{f:g}hz"] = (directory, f"{directory}/{f:g}hz.yaml", float(f))
            else:
                gaits[f"canonical_{f:g}hz"] = (str(csv),) * 2 + (float(f),)
    if config["physics"]["human"]:
        out = rules.human_controller.output
        human = str(out.network if controller else out.combined)
        gaits["human_combined"] = (human, human, float(config["human"]["frequency_hz"]))
    return gaits


def firmware_controllers():
    """Firmware export: controller name -> (controller file, the stage output that holds it), i.e. the
    combined human controller and the Canonical application's (one per canonical.frequencies_hz)."""
    found = {}
    if config["firmware"]["controllers"]["human"]:
        network = str(rules.human_controller.output.network)
        found["human_combined"] = (network, network)
    if config["firmware"]["controllers"]["canonical"]:
        directory = str(rules.canonical_application.output.directory)
        for f in config["canonical"]["frequencies_hz"]:
            found[f"canonical_{f:g}hz"] = (f"{directory}/{f:g}hz.yaml", directory)
    return found
