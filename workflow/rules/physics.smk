# Does it walk? (issues 12 and 21; docs/physics.md): every gait the pipeline makes (the Canonical
# application's 20 ms commands, the combined human controller) through the thesis' glued-foot
# torque analysis and a MuJoCo model of the RedBot on its pole, in both readings of the pole's
# attachment (physics.readings); per gait the open-loop disturbance baseline; the validation
# against the thesis' hardware observations; the sensitivity of every assumed number; when
# physics.search.enabled, the physics as a GA objective for the readout.
import re

PHYS = "results/physics"
PHYS_CFG = config["physics"]
PHYSICS_GAITS = physics_gaits()
PHYSICS_READINGS = list(PHYS_CFG["readings"])
PHYSICS_SEARCH = [f"{f:g}" for f in PHYS_CFG["search"]["frequencies_hz"]] if PHYS_CFG["search"]["enabled"] else []
PHYSICS_RUNS = [f"{g}_{p}" for g in PHYSICS_GAITS for p in PHYSICS_READINGS]
_DSPIC = PHYS_CFG["validation"]["dspic"]["controller"]
# the 1.5 Hz network controllers are files inside canonical_networks' directory output: wait for the directory
_NETWORKS = str(rules.canonical_networks.output.directory)
PHYSICS_DSPIC_INPUT = _NETWORKS if os.path.dirname(os.path.normpath(_DSPIC)) == _NETWORKS else _DSPIC


# the model's settings objects check the section before any job is planned (`snakemake -n` included)
try:
    from cpg.physics.evaluate import check_physics_config

    check_physics_config(PHYS_CFG, list(PHYSICS_GAITS))
except UserError as exc:
    raise WorkflowError(str(exc)) from None


rule physics_gait:
    """One gait in one reading: torque analysis, the verdict run, the disturbance scenarios, GIF, figures, recording."""
    input:
        gait=lambda wc: PHYSICS_GAITS[wc.gait][0],
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        summary=f"{PHYS}/{{gait}}_{{pitch}}.json",
        disturbance=f"{PHYS}/disturbance_{{gait}}_{{pitch}}.json",
        video=f"{PHYS}/{{gait}}_{{pitch}}.gif",
        torques=f"{PHYS}/fig_{{gait}}_{{pitch}}_torques.png",
        run=f"{PHYS}/fig_{{gait}}_{{pitch}}_run.png",
        mcap=f"{PHYS}/recordings/{{gait}}_{{pitch}}.mcap",
        rrd=f"{PHYS}/recordings/{{gait}}_{{pitch}}.rrd",
        disturbance_recordings=directory(f"{PHYS}/recordings/disturbance/{{gait}}_{{pitch}}"),
    log:
        "logs/physics_gait/{gait}_{pitch}.log",
    benchmark:
        "results/benchmarks/physics_gait/{gait}_{pitch}.tsv"
    wildcard_constraints:
        gait="|".join(re.escape(g) for g in PHYSICS_GAITS) or "no_gait",
        pitch="locked|free",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 600 MB
        mem_mb=1500,
        runtime=30,  # minutes
    params:
        settings=settings("physics", "recording"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[wc.gait][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[wc.gait][2],
    script:
        "../scripts/physics_gait.py"


rule physics_validation:
    """The thesis' hardware observations against the model: cannot run, the dsPIC and playback walks, the knee fault, pushes."""
    input:
        summaries=expand(f"{PHYS}/{{run}}.json", run=PHYSICS_RUNS),
        disturbances=expand(f"{PHYS}/disturbance_{{run}}.json", run=PHYSICS_RUNS),
        dspic=PHYSICS_DSPIC_INPUT,
        playback=PHYS_CFG["validation"]["playback"]["table"],
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        table=f"{PHYS}/validation.csv",
        result=f"{PHYS}/validation.json",
        figure=f"{PHYS}/fig_knee_fault.png",
        recordings=directory(f"{PHYS}/recordings/validation"),
    log:
        "logs/physics_validation/validation.log",
    benchmark:
        "results/benchmarks/physics_validation/validation.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 800 MB
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("physics", "recording"),  # rerun when these config sections change
        readings=PHYSICS_READINGS,
        dspic=_DSPIC,
    script:
        "../scripts/physics_validation.py"


rule physics_sensitivity:
    """Every assumed parameter of the model at physics.sensitivity.factors on one gait."""
    input:
        gait=lambda wc: PHYSICS_GAITS[PHYS_CFG["sensitivity"]["gait"]][0],
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        table=f"{PHYS}/sensitivity.csv",
        recordings=directory(f"{PHYS}/recordings/sensitivity"),
    log:
        "logs/physics_sensitivity/sensitivity.log",
    benchmark:
        "results/benchmarks/physics_sensitivity/sensitivity.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 600 MB
        mem_mb=1500,
        runtime=30,  # minutes
    params:
        settings=settings("physics"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[PHYS_CFG["sensitivity"]["gait"]][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[PHYS_CFG["sensitivity"]["gait"]][2],
    script:
        "../scripts/physics_sensitivity.py"


rule physics_search:
    """Beyond the thesis: the breeder GA tunes the Canonical readout (hip scaling, knee scaling and lag) for speed in the contact simulation."""
    input:
        gait=lambda wc: PHYSICS_GAITS[f"canonical_{wc.f}hz"][0],
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        result=f"{PHYS}/search_{{f}}hz.json",
        figure=f"{PHYS}/fig_search_{{f}}hz.png",
    log:
        "logs/physics_search/{f}hz.log",
    benchmark:
        "results/benchmarks/physics_search/{f}hz.tsv"
    wildcard_constraints:
        f=r"[0-9.]+",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 500 MB
        mem_mb=1000,
        runtime=60,  # minutes
    params:
        settings=settings("physics", "seed"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[f"canonical_{wc.f}hz"][1],
    script:
        "../scripts/physics_search.py"


rule physics:
    """The report section: validation, verdict (both readings), disturbance baseline, sensitivity, servo margins, videos."""
    input:
        summaries=expand(f"{PHYS}/{{run}}.json", run=PHYSICS_RUNS),
        disturbances=expand(f"{PHYS}/disturbance_{{run}}.json", run=PHYSICS_RUNS),
        videos=expand(f"{PHYS}/{{run}}.gif", run=PHYSICS_RUNS),
        figures=expand(f"{PHYS}/fig_{{run}}_{{kind}}.png", run=PHYSICS_RUNS, kind=["torques", "run"]),
        validation=f"{PHYS}/validation.json",
        knee_fault=f"{PHYS}/fig_knee_fault.png",
        sensitivity=f"{PHYS}/sensitivity.csv",
        searches=expand(f"{PHYS}/search_{{f}}hz.json", f=PHYSICS_SEARCH),
        search_figures=expand(f"{PHYS}/fig_search_{{f}}hz.png", f=PHYSICS_SEARCH),
    output:
        section=f"{PHYS}/section.html",
        verdict=f"{PHYS}/verdict.csv",
        disturbance=f"{PHYS}/disturbance.csv",
        ladder=f"{PHYS}/push_ladder.csv",
        ladder_figure=f"{PHYS}/fig_push_ladder.png",
    log:
        "logs/physics/section.log",
    benchmark:
        "results/benchmarks/physics/section.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 500 MB
        mem_mb=1000,
        runtime=10,  # minutes
    params:
        settings=settings("physics"),  # rerun when these config sections change
        runs=PHYSICS_RUNS,
    script:
        "../scripts/physics_section.py"


if PHYSICS_GAITS:
    STAGE_TARGETS.extend([f"{PHYS}/verdict.csv", f"{PHYS}/validation.csv", f"{PHYS}/section.html"])
    REPORT_SECTIONS.append(f"{PHYS}/section.html")
