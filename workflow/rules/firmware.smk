# Firmware export (issue 10, docs/firmware.md): every controller the pipeline writes as C,
# built for host / Cortex-M3 / AVR, checked against the Python float64 backend, budgeted.

FW = config["firmware"]
FW_DIR = "results/firmware"


FW_CONTROLLERS = firmware_controllers()


rule firmware_check:
    """One controller as C in every format, built for each target with tools, checked (equivalence, budgets, sizes, no float)."""
    input:
        controller=lambda wc: FW_CONTROLLERS[wc.controller][1],
    output:
        # one job per controller for export, builds and checks: a job's start-up (imports, numba's cache) was half its time
        exports=[directory(f"{FW_DIR}/{{controller}}/{fmt}") for fmt in FW["formats"]],
        checks=f"{FW_DIR}/{{controller}}/checks.json",
        angles=f"{FW_DIR}/{{controller}}/angles.csv",
        mcap=f"{FW_DIR}/{{controller}}/recordings/firmware.mcap",
        rrd=f"{FW_DIR}/{{controller}}/recordings/firmware.rrd",
    log:
        "logs/firmware_check/{controller}.log",
    benchmark:
        "results/benchmarks/firmware_check/{controller}.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:  # requests on a cluster (profiles/slurm): a range run and three cross builds per format, 60 s runs, QEMU and simavr budgets
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("firmware"),  # rerun when these config sections change
        controller_file=lambda wc: FW_CONTROLLERS[wc.controller][0],
        formats=FW["formats"],
    script:
        "../scripts/firmware_check.py"


rule firmware:
    """The report section: code size, budgets per target and format, equivalence, C vs Python angles, the thesis' 21 ms."""
    input:
        checks=expand(f"{FW_DIR}/{{controller}}/checks.json", controller=list(FW_CONTROLLERS)),
        angles=expand(f"{FW_DIR}/{{controller}}/angles.csv", controller=list(FW_CONTROLLERS)),
    output:
        section=f"{FW_DIR}/section.html",
        figure=report(f"{FW_DIR}/fig_c_vs_python.png", caption="../report/firmware.rst", category="Firmware"),
        summary=f"{FW_DIR}/summary.json",
    log:
        "logs/firmware/section.log",
    benchmark:
        "results/benchmarks/firmware/section.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,  # minutes
    params:
        settings=settings("firmware"),  # rerun when these config sections change
    script:
        "../scripts/firmware_section.py"


STAGE_TARGETS.append(f"{FW_DIR}/summary.json")
REPORT_SECTIONS.append(f"{FW_DIR}/section.html")
