# Checks of every controller file the pipeline writes (docs/controller.md): float32 against
# float64, the start-up policy, joint limits of the written tables, reproduction by an instance.


rule controller_checks:
    """Float32 vs float64, start-up, joint limits and reproduction of every written controller."""
    input:
        human=rules.human_controller.output.network,
        human_tables=[rules.human_controller.output.combined, rules.human_controller.output.playback],
        canonical_dir=rules.canonical_application.output.directory,
        canonical_tables=rules.canonical_application.output.csv,
    output:
        summary="results/controller/checks.json",
        section="results/controller/section.html",
    log:
        "logs/controller_checks/checks.log",
    benchmark:
        "results/benchmarks/controller_checks/checks.tsv"
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=30,  # minutes
    params:
        settings=settings("controller", "canonical"),  # rerun when these config sections change
    script:
        "../scripts/controller_checks.py"


STAGE_TARGETS.append(str(rules.controller_checks.output.section))
REPORT_SECTIONS.append(str(rules.controller_checks.output.section))
