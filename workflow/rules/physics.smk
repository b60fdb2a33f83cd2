# Does it walk? (issue 12; docs/physics.md): every gait the pipeline makes (the Canonical
# application's 20 ms commands, the combined human controller) through the thesis' glued-foot
# torque analysis and a MuJoCo contact simulation; the verdict table, a friction sweep for the
# best gait and, when physics.search.enabled, the physics as a GA objective for the readout.
import re

PHYS = "results/physics"
PHYS_CFG = config["physics"]
PHYSICS_GAITS = physics_gaits()
PHYSICS_SEARCH = [f"{f:g}" for f in PHYS_CFG["search"]["frequencies_hz"]] if PHYS_CFG["search"]["enabled"] else []


rule physics_gait:
    """One gait: torque analysis, 10 s contact simulation, GIF, figures and a physics recording."""
    input:
        gait=lambda wc: PHYSICS_GAITS[wc.gait][0],
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        summary=f"{PHYS}/{{gait}}.json",
        video=f"{PHYS}/{{gait}}.gif",
        torques=f"{PHYS}/fig_{{gait}}_torques.png",
        run=f"{PHYS}/fig_{{gait}}_run.png",
        mcap=f"{PHYS}/recordings/{{gait}}.mcap",
        rrd=f"{PHYS}/recordings/{{gait}}.rrd",
    params:
        settings=settings("physics", "recording"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[wc.gait][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[wc.gait][2],
    wildcard_constraints:
        gait="|".join(re.escape(g) for g in PHYSICS_GAITS) or "no_gait",
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 500 MB
        mem_mb=1000,
        runtime=30,  # minutes
    log:
        "logs/physics_gait/{gait}.log",
    benchmark:
        "results/benchmarks/physics_gait/{gait}.tsv"
    conda:
        "../envs/cpg.yaml"
    script:
        "../scripts/physics_gait.py"


rule physics_friction:
    """The friction sweep (physics.friction_sweep) for the best walking gait of the verdict table."""
    input:
        summaries=expand(f"{PHYS}/{{gait}}.json", gait=PHYSICS_GAITS),
        gaits=sorted({waits for waits, _, _ in PHYSICS_GAITS.values()}),
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        sweep=f"{PHYS}/friction_sweep.json",
        figure=f"{PHYS}/fig_friction_sweep.png",
    params:
        settings=settings("physics"),  # rerun when these config sections change
        gaits={name: {"path": path, "frequency_hz": f} for name, (_, path, f) in PHYSICS_GAITS.items()},
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 500 MB
        mem_mb=1000,
        runtime=30,  # minutes
    log:
        "logs/physics_friction/friction_sweep.log",
    benchmark:
        "results/benchmarks/physics_friction/friction_sweep.tsv"
    conda:
        "../envs/cpg.yaml"
    script:
        "../scripts/physics_friction.py"


rule physics_search:
    """Beyond the thesis: the breeder GA tunes the Canonical readout (hip scaling, knee scaling and lag) for speed in the contact simulation."""
    input:
        gait=lambda wc: PHYSICS_GAITS[f"canonical_{wc.f}hz"][0],
        geometry=PHYS_CFG["geometry"],
        servos=PHYS_CFG["servos"],
    output:
        result=f"{PHYS}/search_{{f}}hz.json",
        figure=f"{PHYS}/fig_search_{{f}}hz.png",
    params:
        settings=settings("physics", "seed"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[f"canonical_{wc.f}hz"][1],
    wildcard_constraints:
        f=r"[0-9.]+",
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 500 MB
        mem_mb=1000,
        runtime=60,  # minutes
    log:
        "logs/physics_search/{f}hz.log",
    benchmark:
        "results/benchmarks/physics_search/{f}hz.tsv"
    conda:
        "../envs/cpg.yaml"
    script:
        "../scripts/physics_search.py"


rule physics:
    """The report section: verdict table, servo margins, glued vs contact torques, friction sweep, search, videos."""
    input:
        summaries=expand(f"{PHYS}/{{gait}}.json", gait=PHYSICS_GAITS),
        videos=expand(f"{PHYS}/{{gait}}.gif", gait=PHYSICS_GAITS),
        figures=expand(f"{PHYS}/fig_{{gait}}_{{kind}}.png", gait=PHYSICS_GAITS, kind=["torques", "run"]),
        sweep=f"{PHYS}/friction_sweep.json",
        sweep_figure=f"{PHYS}/fig_friction_sweep.png",
        searches=expand(f"{PHYS}/search_{{f}}hz.json", f=PHYSICS_SEARCH),
        search_figures=expand(f"{PHYS}/fig_search_{{f}}hz.png", f=PHYSICS_SEARCH),
    output:
        section=f"{PHYS}/section.html",
        verdict=f"{PHYS}/verdict.csv",
    params:
        settings=settings("physics"),  # rerun when these config sections change
        gaits=list(PHYSICS_GAITS),
    threads: 1
    resources:  # requests on a cluster (profiles/slurm); measured peak memory < 500 MB
        mem_mb=1000,
        runtime=10,  # minutes
    log:
        "logs/physics/section.log",
    benchmark:
        "results/benchmarks/physics/section.tsv"
    conda:
        "../envs/cpg.yaml"
    script:
        "../scripts/physics_section.py"


if PHYSICS_GAITS:
    STAGE_TARGETS.extend([f"{PHYS}/verdict.csv", f"{PHYS}/section.html"])
    REPORT_SECTIONS.append(f"{PHYS}/section.html")
