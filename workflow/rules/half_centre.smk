# Thesis chapters 8-10: RK4 check, single neurons, half-centre oscillators, NSGA-II spike counts.
HC = "results/half_centre"


rule half_centre_runs:
    """Thesis chapters 8 and 10: RK4 check, single neuron, IFA and IFA2 half-centres, the 1.5 Hz half-centre; figures and recordings."""
    input:
        config["half_centre"]["single_neuron"]["table"],
        config["half_centre"]["table04"]["table"],
        config["half_centre"]["table07"]["table"],
    output:
        summary=f"{HC}/runs.json",
        recordings=directory(f"{HC}/recordings"),
        fig_rk4=report(f"{HC}/fig_rk4.png", caption="../report/half_centre.rst", category="Half-centre"),
        fig_single=report(f"{HC}/fig_single_neuron.png", caption="../report/half_centre.rst", category="Half-centre"),
        fig_ifa=report(f"{HC}/fig_hco_ifa.png", caption="../report/half_centre.rst", category="Half-centre"),
        fig_ifa2=report(f"{HC}/fig_hco_ifa2.png", caption="../report/half_centre.rst", category="Half-centre"),
        fig_frequency=report(f"{HC}/fig_hco_frequency.png", caption="../report/half_centre.rst", category="Half-centre"),
        fig_1p5hz=report(f"{HC}/fig_hco_1p5hz.png", caption="../report/half_centre.rst", category="Half-centre"),
    log:
        "logs/half_centre/runs.log",
    benchmark:
        "results/benchmarks/half_centre/runs.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "half_centre", "recording"),  # rerun when these config sections change
    script:
        "../scripts/half_centre_runs.py"


rule half_centre_nsga2:
    """Thesis section 9.3: the NSGA-II spike-count search (repeats over seeds) and its figures."""
    input:
        config["half_centre"]["nsga2"]["bounds"],
        config["half_centre"]["table07"]["table"],
    output:
        population=f"{HC}/nsga2_population.csv",
        generations=f"{HC}/nsga2_generations.csv",
        summary=f"{HC}/nsga2.json",
        fig_counts=report(f"{HC}/fig_nsga2_counts.png", caption="../report/half_centre_nsga2.rst", category="Half-centre"),
        fig_convergence=report(f"{HC}/fig_nsga2_convergence.png", caption="../report/half_centre_nsga2.rst", category="Half-centre"),
    log:
        "logs/half_centre/nsga2.log",
    benchmark:
        "results/benchmarks/half_centre/nsga2.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "half_centre", "recording"),  # rerun when these config sections change
    script:
        "../scripts/half_centre_nsga2.py"


rule half_centre:
    """The report section of the half-centre stage (thesis chapters 8-10 against this project's runs)."""
    input:
        runs=rules.half_centre_runs.output.summary,
        search=rules.half_centre_nsga2.output.summary,
        fig_rk4=rules.half_centre_runs.output.fig_rk4,
        fig_single=rules.half_centre_runs.output.fig_single,
        fig_ifa=rules.half_centre_runs.output.fig_ifa,
        fig_ifa2=rules.half_centre_runs.output.fig_ifa2,
        fig_frequency=rules.half_centre_runs.output.fig_frequency,
        fig_1p5hz=rules.half_centre_runs.output.fig_1p5hz,
        fig_counts=rules.half_centre_nsga2.output.fig_counts,
        fig_convergence=rules.half_centre_nsga2.output.fig_convergence,
    output:
        section=f"{HC}/section.html",
    log:
        "logs/half_centre/section.log",
    benchmark:
        "results/benchmarks/half_centre/section.tsv"
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=10,  # minutes
    params:
        settings=settings("seed", "half_centre", "recording"),  # rerun when these config sections change
    script:
        "../scripts/half_centre_section.py"


STAGE_TARGETS.append(str(rules.half_centre.output.section))
REPORT_SECTIONS.append(str(rules.half_centre.output.section))
