# Stage 2 (docs/model.md#stage-2-phases, thesis 15.1.2): PHASES sweeps on the stage-1 oscillators; statistics over seeds.
S2 = "results/stage2"
STAGE2_SWEEPS = list(config["stage2"]["sweeps"])
STAGE2_SWEEP_BENCHMARK = "results/benchmarks/stage2_phase/sweep_{sweep}.tsv"
STATISTICS_SEEDS = list(range(config["stage1"]["statistics_seeds"]))


wildcard_constraints:
    sweep="|".join(STAGE2_SWEEPS),
    seed=r"\d+",


rule stage2_phase_sweep:
    """Stage 2 (PHASES): the GA sets a third neuron's phase for every target of one sweep."""
    input:
        table=rules.stage1_frequency_sweep.output.table,
        extra=rules.stage1_frequency_sweep.output.extra,
    output:
        table=f"{S2}/{{sweep}}.csv",
        history=f"{S2}/history/{{sweep}}.csv",
    log:
        "logs/stage2_phase/sweep_{sweep}.log",
    benchmark:
        STAGE2_SWEEP_BENCHMARK
    priority: PRIORITY["stage2_phase_sweep"]
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=30,  # minutes
    params:
        settings=settings("seed", "stage1", "stage2", "recording"),  # rerun when these config sections change
    script:
        "../scripts/stage2_phase_sweep.py"


rule stage2_phase_seed:
    """Statistics mode: stages 1 and 2 for one more seed."""
    input:
        trial=config["stage1"]["trial_solution"],
    output:
        stage1="results/statistics/seed_{seed}/stage1.csv",
        stage2="results/statistics/seed_{seed}/stage2.csv",
    log:
        "logs/stage2_phase/seed_{seed}.log",
    benchmark:
        "results/benchmarks/stage2_phase/seed_{seed}.tsv"
    priority: PRIORITY["stage2_phase_seed"]
    group:
        "stage_statistics_seeds"  # on a cluster, seeds are bundled into jobs (profiles/slurm group-components)
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=30,  # minutes
    params:
        settings=settings("seed", "stage1", "stage2", "recording"),  # rerun when these config sections change
    script:
        "../scripts/stage_statistics_seed.py"


rule stage2_phase_statistics:
    """Statistics mode: success rates and generation counts of stages 1 and 2 over the seeds."""
    input:
        stage1=expand(rules.stage2_phase_seed.output.stage1, seed=STATISTICS_SEEDS),
        stage2=expand(rules.stage2_phase_seed.output.stage2, seed=STATISTICS_SEEDS),
    output:
        stage1="results/statistics/stage1.csv",
        stage2="results/statistics/stage2.csv",
        stage1_runs="results/statistics/stage1_runs.csv",  # every seed's rows, for the report's distributions
        stage2_runs="results/statistics/stage2_runs.csv",
    log:
        "logs/stage2_phase/statistics.log",
    benchmark:
        "results/benchmarks/stage2_phase/statistics.tsv"
    localrule: True  # a light aggregation: on a cluster it runs beside Snakemake, not as a SLURM job
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=10,  # minutes
    params:
        settings=settings("seed", "stage1", "stage2", "recording"),  # rerun when these config sections change
        seeds=STATISTICS_SEEDS,
    script:
        "../scripts/stage_statistics.py"


rule stage2_phase_record:
    """MCAP and .rrd recordings of the stage-2 networks."""
    input:
        table=rules.stage1_frequency_sweep.output.table,
        extra=rules.stage1_frequency_sweep.output.extra,
        sweeps=expand(rules.stage2_phase_sweep.output.table, sweep=STAGE2_SWEEPS),
    output:
        directory=directory(f"{S2}/recordings"),
    log:
        "logs/stage2_phase/record.log",
    benchmark:
        "results/benchmarks/stage2_phase/record.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "stage1", "stage2", "recording"),  # rerun when these config sections change
        stage="stage2_phase",
    script:
        "../scripts/stage_recordings.py"


rule stage2_phase:
    """Stage-2 figures, the replay of the thesis' tables 13 and 14 and the report section."""
    input:
        unpack(stage2_statistics_input),
        sweeps=expand(rules.stage2_phase_sweep.output.table, sweep=STAGE2_SWEEPS),
        histories=expand(rules.stage2_phase_sweep.output.history, sweep=STAGE2_SWEEPS),
        thesis=[config["stage1"]["thesis_table"], *config["stage2"]["thesis_tables"].values()],
        recordings=rules.stage2_phase_record.output.directory,
        # wall time of the search itself, for the report's "whole grid in under 2 minutes" row
        stage1_job_time=STAGE1_SWEEP_BENCHMARK,
        sweep_job_times=expand(STAGE2_SWEEP_BENCHMARK, sweep=STAGE2_SWEEPS),
    output:
        section=f"{S2}/section.html",
        fig_convergence=report(f"{S2}/fig_convergence.png", caption="../report/stage2.rst", category="Stage 2"),
        fig_statistics=f"{S2}/fig_statistics.png" if STATISTICS_SEEDS else [],
        fig_distributions=f"{S2}/fig_seed_distributions.png" if STATISTICS_SEEDS else [],
    log:
        "logs/stage2_phase/section.log",
    benchmark:
        "results/benchmarks/stage2_phase/section.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "stage1", "stage2", "recording"),  # rerun when these config sections change
    script:
        "../scripts/stage2_phase_section.py"


STAGE_TARGETS.append(str(rules.stage2_phase.output.section))
REPORT_SECTIONS.append(str(rules.stage2_phase.output.section))
