# Spikes -> joint angles (docs/model.md#the-filter, docs/model.md#walking-networks, docs/model.md#canonical-application): filter design, the 1.5 Hz
# networks of chapter 13, and the GA's oscillators in the Canonical network (16.3).
CAN = "results/canonical"


CANONICAL_CSVS = [f"{CAN}/{f:g}hz.csv" for f in config["canonical"]["frequencies_hz"]]


rule canonical_filter_design:
    """Filter design (thesis Figures 30-34): the 1.5 Hz half-centre's difference signal, its PSD and the filtered hip angle without and with A, B."""
    input:
        table07=config["canonical"]["table07"],
    output:
        summary=f"{CAN}/filter_design.json",
        figure=report(f"{CAN}/fig_filter_design.png", caption="../report/canonical_filter.rst", category="Spikes to angles"),
    log:
        "logs/canonical_filter_design/filter_design.log",
    benchmark:
        "results/benchmarks/canonical_filter_design/filter_design.tsv"
    conda:
        "../envs/cpg.yaml"
    params:
        settings=settings("seed", "half_centre", "canonical", "recording"),  # rerun when these config sections change
    script:
        "../scripts/canonical_filter_design.py"


rule canonical_networks:
    """The 1.5 Hz walking networks (tables 08 and 09): wiring, gait checks, phases, controller files, animations and recordings."""
    input:
        config["canonical"]["table08"],
        config["canonical"]["table09"],
        config["canonical"]["geometry"],
    output:
        summary=f"{CAN}/networks_1p5hz.json",
        directory=directory(f"{CAN}/networks_1p5hz"),
    log:
        "logs/canonical_networks/networks_1p5hz.log",
    benchmark:
        "results/benchmarks/canonical_networks/networks_1p5hz.tsv"
    priority: PRIORITY["long"]
    conda:
        "../envs/cpg.yaml"
    resources:
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("seed", "canonical", "controller", "recording"),  # rerun when these config sections change
    script:
        "../scripts/canonical_networks.py"


rule canonical_application:
    """The Canonical network on this project's stage-1/2 neurons at 0.5-3 Hz (16.3): angles of both legs, table15 vs tuned filters."""
    input:
        unpack(canonical_stage_tables),
        filters_table=config["canonical"]["filters_table"],
        geometry=config["canonical"]["geometry"],
    output:
        csv=CANONICAL_CSVS,
        summary=f"{CAN}/application.json",
        figure=report(f"{CAN}/fig_application.png", caption="../report/canonical_application.rst", category="Spikes to angles"),
        comparison_figure=report(f"{CAN}/fig_application_filters.png", caption="../report/canonical_filters.rst", category="Spikes to angles"),
        directory=directory(f"{CAN}/application"),
    log:
        "logs/canonical_application/application.log",
    benchmark:
        "results/benchmarks/canonical_application/application.tsv"
    priority: PRIORITY["canonical_application"]
    conda:
        "../envs/cpg.yaml"
    resources:
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("seed", "canonical", "controller", "recording"),  # rerun when these config sections change
    script:
        "../scripts/canonical_application.py"


rule canonical:
    """The report section of the spikes-to-angles stage (filter, 1.5 Hz networks, Canonical application)."""
    input:
        filter_design=rules.canonical_filter_design.output.summary,
        filter_figure=rules.canonical_filter_design.output.figure,
        networks=rules.canonical_networks.output.summary,
        network_dir=rules.canonical_networks.output.directory,
        application=rules.canonical_application.output.summary,
        application_figure=rules.canonical_application.output.figure,
        comparison_figure=rules.canonical_application.output.comparison_figure,
        application_dir=rules.canonical_application.output.directory,
    output:
        section=f"{CAN}/section.html",
    log:
        "logs/canonical/section.log",
    benchmark:
        "results/benchmarks/canonical/section.tsv"
    conda:
        "../envs/cpg.yaml"
    resources:
        runtime=10,  # minutes
    params:
        settings=settings("seed", "canonical", "controller", "recording"),  # rerun when these config sections change
    script:
        "../scripts/canonical_section.py"


STAGE_TARGETS.extend([*map(str, rules.canonical_application.output.csv), str(rules.canonical.output.section)])
REPORT_SECTIONS.append(str(rules.canonical.output.section))
