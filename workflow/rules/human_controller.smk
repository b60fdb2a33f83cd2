# Human-like controller (docs/model.md#human-like-controller; docs/human_controller.md): evolve and prune the Figure 54
# network per joint, merge hip and knee into one two-leg controller, statistics over seeds.

HUMAN = config["human"]
HUMAN_JOINTS = ["hip", "knee"]
HUMAN_SEEDS = HUMAN["statistics_seeds"]
HUMAN_EVOLVE_BENCHMARK = "results/benchmarks/human_controller_evolve/{joint}.tsv"
HUMAN_SEED_BENCHMARK = "results/benchmarks/human_controller_seed/{joint}_seed{seed}.tsv"


rule human_controller_evolve:
    """Evolve, prune (Figure 55) and refine the network that follows one human joint (hip or knee)."""
    input:
        unpack(human_inputs),
    output:
        network="results/human/{joint}.yaml",
        thesis_network="results/human/{joint}_thesis_protocol.yaml",
        run="results/human/{joint}_run.json",
        history="results/human/{joint}_history.csv",
    log:
        "logs/human_controller_evolve/{joint}.log",
    benchmark:
        HUMAN_EVOLVE_BENCHMARK
    wildcard_constraints:
        joint="hip|knee",
    priority: PRIORITY["human_controller_evolve"]
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=60,  # minutes
    params:
        settings=settings("seed", "gait", "human", "controller", "recording"),  # rerun when these config sections change
        seed=HUMAN["seed"],
    script:
        "../scripts/human_controller_evolve.py"


rule human_controller_seed:
    """Statistics mode: the human-joint protocol for one more seed."""
    input:
        unpack(human_inputs),
    output:
        run="results/human/statistics/{joint}_seed{seed}.json",
    log:
        "logs/human_controller_seed/{joint}_seed{seed}.log",
    benchmark:
        HUMAN_SEED_BENCHMARK
    wildcard_constraints:
        joint="hip|knee",
        seed=r"\d+",
    priority: lambda wc: PRIORITY["long"] if wc.joint == "knee" else 0  # knee runs take 3-10x longer
    group:
        "human_statistics_seeds"  # on a cluster, seeds are bundled into jobs (profiles/slurm group-components)
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=60,  # minutes
    params:
        settings=settings("seed", "gait", "human", "controller", "recording"),  # rerun when these config sections change
        seed=lambda wc: int(wc.seed),
    script:
        "../scripts/human_controller_evolve.py"


rule human_controller_statistics:
    """Statistics mode: MSE and surviving neurons of the human-joint protocol over the seeds."""
    input:
        runs=expand(rules.human_controller_seed.output.run, joint=HUMAN_JOINTS, seed=HUMAN_SEEDS),
        thesis=HUMAN["thesis_results"],
    output:
        table="results/human/statistics.csv",
        figure=report("results/human/fig_statistics.png", caption="../report/human.rst", category="Human controller"),
    log:
        "logs/human_controller_statistics/statistics.log",
    benchmark:
        "results/benchmarks/human_controller_statistics/statistics.tsv"
    localrule: True  # a light aggregation: on a cluster it runs beside Snakemake, not as a SLURM job
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=10,  # minutes
    params:
        settings=settings("seed", "gait", "human", "controller", "recording"),  # rerun when these config sections change
    script:
        "../scripts/human_controller_statistics.py"


rule human_controller:
    """The combined two-leg controller from the hip and knee networks: angles, playback table, recordings, report section."""
    input:
        unpack(human_inputs),
        runs=expand(rules.human_controller_evolve.output.run, joint=HUMAN_JOINTS),
        histories=expand(rules.human_controller_evolve.output.history, joint=HUMAN_JOINTS),
        statistics=[rules.human_controller_statistics.output.table] if HUMAN_SEEDS else [],
        thesis=HUMAN["thesis_results"],
        # job times for the section (kept out of the results, which stay byte-identical between runs)
        evolve_job_times=expand(HUMAN_EVOLVE_BENCHMARK, joint=HUMAN_JOINTS),
        seed_job_times=expand(HUMAN_SEED_BENCHMARK, joint=HUMAN_JOINTS, seed=HUMAN_SEEDS),
    output:
        network="results/human/combined.yaml",
        combined="results/human/combined.csv",
        playback="results/human/playback_table.csv",
        mcap="results/human/recordings/combined.mcap",
        rrd="results/human/recordings/combined.rrd",
        summary="results/human/summary.json",
        section="results/human/section.html",
        figures=[
            report(f"results/human/fig_{name}.png", caption="../report/human.rst", category="Human controller")
            for name in ("survivors", "spikes", "trajectories", "convergence", "combined")
        ],
    log:
        "logs/human_controller/human_controller.log",
    benchmark:
        "results/benchmarks/human_controller/human_controller.tsv"
    conda:
        "../envs/cpg.yaml"
    resources:
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("seed", "gait", "human", "controller", "recording"),  # rerun when these config sections change
    script:
        "../scripts/human_controller.py"


STAGE_TARGETS.extend([str(rules.human_controller.output.combined), str(rules.human_controller.output.playback)])
REPORT_SECTIONS.append(str(rules.human_controller.output.section))
