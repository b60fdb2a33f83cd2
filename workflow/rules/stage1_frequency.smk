# Stage 1 (docs/model.md#stage-1-oscillations, thesis 15.1.1): OSCILLATIONS sweep over frequencies with behavioural memory.
S1 = "results/stage1"
STAGE1_SWEEP_BENCHMARK = "results/benchmarks/stage1_frequency/sweep.tsv"


rule stage1_frequency_sweep:
    """Stage 1 (OSCILLATIONS): the breeder GA evolves the half-centre for every frequency, with behavioural memory."""
    input:
        trial=config["stage1"]["trial_solution"],
    output:
        table=f"{S1}/frequency_table.csv",
        extra=f"{S1}/extra_frequencies.csv",
        history=f"{S1}/history.csv",
    log:
        "logs/stage1_frequency/sweep.log",
    benchmark:
        STAGE1_SWEEP_BENCHMARK
    priority: PRIORITY["stage1_frequency_sweep"]
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=30,  # minutes
    params:
        settings=settings("seed", "stage1", "recording"),  # rerun when these config sections change
    script:
        "../scripts/stage1_frequency_sweep.py"


rule stage1_frequency_record:
    """MCAP and .rrd recordings of the stage-1 oscillators."""
    input:
        table=rules.stage1_frequency_sweep.output.table,
        extra=rules.stage1_frequency_sweep.output.extra,
    output:
        directory=directory(f"{S1}/recordings"),
    log:
        "logs/stage1_frequency/record.log",
    benchmark:
        "results/benchmarks/stage1_frequency/record.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "stage1", "recording"),  # rerun when these config sections change
        stage="stage1_frequency",
    script:
        "../scripts/stage_recordings.py"


rule stage1_frequency:
    """Stage-1 figures, the replay of the thesis' table12 and the report section."""
    input:
        unpack(stage1_statistics_input),
        table=rules.stage1_frequency_sweep.output.table,
        extra=rules.stage1_frequency_sweep.output.extra,
        history=rules.stage1_frequency_sweep.output.history,
        thesis=config["stage1"]["thesis_table"],
        thesis_table14=config["stage2"]["thesis_tables"]["phase_i23x1000"],  # its reprinted 0.5 Hz ginc
        recordings=rules.stage1_frequency_record.output.directory,
    output:
        section=f"{S1}/section.html",
        fig_sweep=report(f"{S1}/fig_frequency_sweep.png", caption="../report/stage1.rst", category="Stage 1"),
        fig_convergence=report(f"{S1}/fig_convergence.png", caption="../report/stage1.rst", category="Stage 1"),
        fig_statistics=f"{S1}/fig_statistics.png" if config["stage1"]["statistics_seeds"] > 0 else [],
        fig_distributions=f"{S1}/fig_seed_distributions.png" if config["stage1"]["statistics_seeds"] > 0 else [],
    log:
        "logs/stage1_frequency/section.log",
    benchmark:
        "results/benchmarks/stage1_frequency/section.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "stage1", "stage2", "recording"),  # rerun when these config sections change
    script:
        "../scripts/stage1_frequency_section.py"


STAGE_TARGETS.append(str(rules.stage1_frequency.output.section))
REPORT_SECTIONS.append(str(rules.stage1_frequency.output.section))
