# Human gait data -> one closed gait cycle in RedBot conventions (docs/model.md#conventions; docs/gait.md).


rule gait_ingest:
    """OpenSim's subject01 walk -> one closed gait cycle in RedBot conventions, its figure and report section."""
    input:
        series=config["gait"]["series"],
        events=config["gait"]["events"],
    output:
        cycle="results/gait/cycle.csv",
        figure=report("results/gait/cycle.png", caption="../report/gait_cycle.rst", category="Gait"),
        summary="results/gait/summary.json",
        section="results/gait/section.html",
    log:
        "logs/gait_ingest/gait_ingest.log",
    benchmark:
        "results/benchmarks/gait_ingest/gait_ingest.tsv"
    priority: PRIORITY["gait_ingest"]
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=10,  # minutes
    params:
        settings=settings("seed", "gait"),  # rerun when these config sections change
    script:
        "../scripts/gait_ingest.py"


STAGE_TARGETS.append(str(rules.gait_ingest.output.cycle))
REPORT_SECTIONS.append(str(rules.gait_ingest.output.section))
