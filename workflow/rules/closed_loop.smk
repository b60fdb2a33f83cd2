# Closed loop (issue 22 items 2-5; docs/closed_loop.md): each base controller (closed_loop.bases: physics gaits)
# gets sensor inputs whose currents the breeder GA evolves in the contact simulation, in each reading of the pole
# (closed_loop.readings); then open loop against closed loop on the same scenarios and seeds, the phase-response
# curve and the speed change through the drive; the report section.
CL = "results/closed_loop"
CL_CFG = config["closed_loop"]
CL_RUNS = [f"{b}_{p}" for b in CL_CFG["bases"] for p in CL_CFG["readings"]]
CL_ABLATION = [f"{b}_{p}" for b in CL_CFG["ablation"]["bases"] for p in CL_CFG["ablation"]["readings"]]
CL_ROBUST = [f"{b}_{p}" for b in CL_CFG["robustness"]["bases"] for p in CL_CFG["readings"]]

try:
    from cpg.protocols.closed_loop import check_closed_loop_config

    check_closed_loop_config(CL_CFG, list(PHYSICS_GAITS))
except UserError as exc:
    raise WorkflowError(str(exc)) from None


rule closed_loop_evolve:
    """The breeder GA evolves one base controller's sensor feedback in one reading of the pole."""
    input:
        unpack(closed_loop_base),
    output:
        controller=f"{CL}/{{base}}_{{pitch}}/controller.yaml",
        history=f"{CL}/{{base}}_{{pitch}}/history.csv",
        result=f"{CL}/{{base}}_{{pitch}}/evolve.json",
        figure=f"{CL}/{{base}}_{{pitch}}/fig_history.png",
    log:
        "logs/closed_loop/evolve_{base}_{pitch}.log",
    benchmark:
        "results/benchmarks/closed_loop/evolve_{base}_{pitch}.tsv"
    wildcard_constraints:
        base="|".join(re.escape(b) for b in CL_CFG["bases"]),
        pitch="locked|free",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm)
        mem_mb=1500,
        runtime=60,  # minutes
    params:
        settings=settings("closed_loop", "physics"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[wc.base][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[wc.base][2],
    script:
        "../scripts/closed_loop_evolve.py"


rule closed_loop_robustness:
    """Open loop against closed loop on the same scenarios and seeds, closed_loop.robustness.trials per cell."""
    input:
        unpack(closed_loop_base),
        controller=f"{CL}/{{base}}_{{pitch}}/controller.yaml",
    output:
        rows=f"{CL}/{{base}}_{{pitch}}/robustness.json",
    log:
        "logs/closed_loop/robustness_{base}_{pitch}.log",
    benchmark:
        "results/benchmarks/closed_loop/robustness_{base}_{pitch}.tsv"
    wildcard_constraints:
        base="|".join(re.escape(b) for b in CL_CFG["bases"]),
        pitch="locked|free",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm)
        mem_mb=1500,
        runtime=60,  # minutes
    params:
        settings=settings("closed_loop", "physics"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[wc.base][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[wc.base][2],
    script:
        "../scripts/closed_loop_robustness.py"


rule closed_loop_response:
    """The phase-response curve (a push at each phase) and the speed change through the drive input."""
    input:
        unpack(closed_loop_base),
        controller=f"{CL}/{{base}}_{{pitch}}/controller.yaml",
    output:
        result=f"{CL}/{{base}}_{{pitch}}/response.json",
        prc_figure=f"{CL}/{{base}}_{{pitch}}/fig_prc.png",
        drive_figure=f"{CL}/{{base}}_{{pitch}}/fig_drive.png",
        video_open=f"{CL}/{{base}}_{{pitch}}/push_open.gif",
        video_closed=f"{CL}/{{base}}_{{pitch}}/push_closed.gif",
        recordings=directory(f"{CL}/{{base}}_{{pitch}}/recordings"),
    log:
        "logs/closed_loop/response_{base}_{pitch}.log",
    benchmark:
        "results/benchmarks/closed_loop/response_{base}_{pitch}.tsv"
    wildcard_constraints:
        base="|".join(re.escape(b) for b in CL_CFG["bases"]),
        pitch="locked|free",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm)
        mem_mb=1500,
        runtime=30,  # minutes
    params:
        settings=settings("closed_loop", "physics"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[wc.base][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[wc.base][2],
    script:
        "../scripts/closed_loop_response.py"


rule closed_loop_ablation:
    """NOT ON THE REDBOT: the same GA with a body-pitch sensor as one more input (does pitch-free walking need one?)."""
    input:
        unpack(closed_loop_base),
    output:
        result=f"{CL}/{{base}}_{{pitch}}/ablation.json",
        figure=f"{CL}/{{base}}_{{pitch}}/fig_ablation.png",
    log:
        "logs/closed_loop/ablation_{base}_{pitch}.log",
    benchmark:
        "results/benchmarks/closed_loop/ablation_{base}_{pitch}.tsv"
    wildcard_constraints:
        base="|".join(re.escape(b) for b in CL_CFG["bases"]),
        pitch="locked|free",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm)
        mem_mb=1500,
        runtime=60,  # minutes
    params:
        settings=settings("closed_loop", "physics"),  # rerun when these config sections change
        path=lambda wc: PHYSICS_GAITS[wc.base][1],
        frequency_hz=lambda wc: PHYSICS_GAITS[wc.base][2],
    script:
        "../scripts/closed_loop_ablation.py"


rule closed_loop:
    """The report section: fitness history, evolved feedback, robustness table, phase response, speed change."""
    input:
        evolved=expand(f"{CL}/{{run}}/evolve.json", run=CL_RUNS),
        history_figures=expand(f"{CL}/{{run}}/fig_history.png", run=CL_RUNS),
        robustness=expand(f"{CL}/{{run}}/robustness.json", run=CL_ROBUST),
        responses=expand(f"{CL}/{{run}}/response.json", run=CL_RUNS),
        prc_figures=expand(f"{CL}/{{run}}/fig_prc.png", run=CL_RUNS),
        drive_figures=expand(f"{CL}/{{run}}/fig_drive.png", run=CL_RUNS),
        videos=expand(f"{CL}/{{run}}/push_{{loop}}.gif", run=CL_RUNS, loop=["open", "closed"]),
        ablations=expand(f"{CL}/{{run}}/ablation.json", run=CL_ABLATION),
        ablation_figures=expand(f"{CL}/{{run}}/fig_ablation.png", run=CL_ABLATION),
    output:
        section=f"{CL}/section.html",
        robustness=f"{CL}/robustness.csv",
    log:
        "logs/closed_loop/section.log",
    benchmark:
        "results/benchmarks/closed_loop/section.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm)
        mem_mb=1000,
        runtime=10,  # minutes
    params:
        settings=settings("closed_loop"),  # rerun when these config sections change
        intro=(
            "The evolved open-loop controllers get the RedBot's sensors (foot switches, potentiometer angles as the "
            "ADC decodes them) as input currents into named neurons; the breeder GA evolves the currents in the "
            "contact simulation on a seeded sample of the disturbance scenarios, the same for every member of a "
            "generation (docs/closed_loop.md)."
        ),
    script:
        "../scripts/closed_loop_section.py"


if CL_RUNS:
    STAGE_TARGETS.extend([f"{CL}/robustness.csv", f"{CL}/section.html"])
    REPORT_SECTIONS.append(f"{CL}/section.html")
