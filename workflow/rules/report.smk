# The generated, self-contained HTML report: one section per stage, plus provenance.


rule report_provenance:
    """Provenance of the run for the report: commit, config hash, versions, start time."""
    output:
        "results/report/provenance.json",
    log:
        "logs/report/provenance.log",
    benchmark:
        "results/benchmarks/report/provenance.tsv"
    conda:
        "../envs/cpg.yaml"
    resources:
        mem_mb=500,
        runtime=5,  # minutes
    params:
        settings=settings(),  # rerun when these config sections change
    script:
        "../scripts/report_provenance.py"


rule report:
    """The self-contained HTML report: the scorecard, then every stage's section (results/report/index.html)."""
    input:
        provenance=rules.report_provenance.output[0],
        sections=sorted(REPORT_SECTIONS, key=section_order),
    output:
        html=report(REPORT_HTML, caption="../report/report.rst", category="Report"),
        scorecard="results/report/scorecard.json",  # every thesis result with its verdict (reports/build_report.py)
    log:
        "logs/report/report.log",
    benchmark:
        "results/benchmarks/report/report.tsv"
    conda:
        "../envs/cpg.yaml"
    resources:
        mem_mb=2000,
        runtime=10,  # minutes
    params:
        settings=settings(),  # rerun when these config sections change
        python=sys.executable,  # the interpreter running Snakemake (the project's venv)
    shell:
        "{params.python} reports/build_report.py {output.html} {input.provenance} {input.sections} > {log} 2>&1"
