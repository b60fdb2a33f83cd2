# Hardware runs (issue 11, docs/hardware.md): the combined human controller on the robot over the
# serial link, table playback and on-chip CPG, recorded like a simulation and compared with the plan.
# hardware.port: virtual (host build on a pty), qemu (Cortex-M3 under QEMU), or a device path.

HWC = config["hardware"]
HW_DIR = "results/hardware"
HW_PLANS = {"table": rules.human_controller.output.playback, "cpg": rules.human_controller.output.network}


# The `cpg hw` options that shape the link and the virtual robots (servos, injected error), and with the port and the
# on-chip number format those that pick the robot.
HW_LINK_OPTIONS = (
    f"--baud {HWC['baud']} --heartbeat {HWC['heartbeat_s']} "
    f"--servo-lag {HWC['virtual']['servo_lag_s']} --supply {HWC['virtual']['supply_v']} "
    f"--qemu-icount {HWC['qemu_icount']} "
    + " ".join(f"--cal-error {j}:{e.get('gain', 1.0)}:{e.get('offset_deg', 0.0)}" for j, e in HWC["virtual"]["calibration_error"].items())
)
HW_ROBOT_OPTIONS = f"--port {HWC['port']} --number-format {HWC['core_format']} {HW_LINK_OPTIONS}"


# The robot hangs on this machine's serial port (or is emulated here): its rules never go to a cluster.
localrules:
    hardware_calibrate,
    hardware_plant_run,
    hardware_run,
    hardware_retune,
    hardware_faults,
    hardware_closed_loop,


rule hardware_calibrate:
    """Sweep every joint, fit gain and offset from the ADC, check the fit with a second sweep."""
    output:
        calibration=f"{HW_DIR}/calibration/calibration.yaml",
    log:
        "logs/hardware_calibrate/calibrate.log",
    benchmark:
        "results/benchmarks/hardware_calibrate/calibrate.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: workflow.cores  # one robot: one run at a time (a real port cannot be shared)
    resources:
        mem_mb=1000,
        runtime=10,  # minutes
    params:
        settings=settings("hardware"),  # rerun when these config sections change
        python=sys.executable,
        robot=HW_ROBOT_OPTIONS,
        sweep="--levels {levels} --hold {hold_s} --settle {settle_s} --hip-deg {h[0]} {h[1]} --knee-deg {k[0]} {k[1]}".format(
            h=HWC["sweep"]["hip_deg"], k=HWC["sweep"]["knee_deg"], **HWC["sweep"]
        ),
        out_dir=lambda wc, output: os.path.dirname(output.calibration),
    shell:
        "{params.python} -m cpg hw calibrate {params.robot} {params.sweep} " "--out {params.out_dir} > {log} 2>&1"


rule hardware_run:
    """One run of the combined controller on the robot (table playback or on-chip CPG), every sample recorded."""
    input:
        plan=lambda wc: HW_PLANS[wc.mode],
        calibration=[f"{HW_DIR}/calibration/calibration.yaml"] if HWC["calibrate"] else [],
    output:
        run_mcap=f"{HW_DIR}/{{mode}}/run.mcap",
        run_rrd=f"{HW_DIR}/{{mode}}/run.rrd",
        plan_mcap=f"{HW_DIR}/{{mode}}/plan.mcap",
        samples=f"{HW_DIR}/{{mode}}/samples.csv",
    log:
        "logs/hardware_run/{mode}.log",
    benchmark:
        "results/benchmarks/hardware_run/{mode}.tsv"
    wildcard_constraints:
        mode="table|cpg",
    conda:
        "../envs/cpg.yaml"
    threads: workflow.cores  # one robot: one run at a time (a real port cannot be shared)
    resources:
        mem_mb=2000,
        runtime=30,  # minutes (the export of the on-chip CPG runs the controller for 60 s first)
    params:
        settings=settings("hardware"),  # rerun when these config sections change
        python=sys.executable,
        robot=HW_ROBOT_OPTIONS,
        calibration=lambda wc, input: f"--calibration {input.calibration}" if input.calibration else "",
        duration=HWC["duration_s"],
        out_dir=lambda wc, output: os.path.dirname(output.samples),
    shell:
        "{params.python} -m cpg hw run {params.robot} {params.calibration} "
        "--mode {wildcards.mode} {input.plan} --duration {params.duration} --out {params.out_dir} > {log} 2>&1"


# --plant physics needs a virtual robot: a real robot is its own body
HW_PLANT = "--plant physics" if HWC["port"] in ("virtual", "qemu") else ""


APPLICATION_DIR = str(rules.canonical_application.output.directory)


rule hardware_retune:
    """On-line re-tuning (protocol v3): parameter set 0 of hardware.retune, switched by LOAD_PARAMS as scheduled."""
    input:
        # the sets inside the Canonical application's directory output: the files themselves failed the DAG from clean
        sets=lambda wc: sorted({depend_on(f, APPLICATION_DIR) for f in HWC["retune"]["param_sets"]}),
    output:
        run_mcap=f"{HW_DIR}/retune/run.mcap",
        run_rrd=f"{HW_DIR}/retune/run.rrd",
        samples=f"{HW_DIR}/retune/samples.csv",
    log:
        "logs/hardware_retune/retune.log",
    benchmark:
        "results/benchmarks/hardware_retune/retune.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: workflow.cores  # one robot: one run at a time
    resources:
        mem_mb=2000,
        runtime=30,  # minutes (each set's export runs its controller for 60 s first)
    params:
        settings=settings("hardware", "physics"),  # rerun when these config sections change
        python=sys.executable,
        robot=f"{HW_ROBOT_OPTIONS} {HW_PLANT}",
        first_set=HWC["retune"]["param_sets"][0],
        param_sets=" ".join(f"--param-set {f}" for f in HWC["retune"]["param_sets"][1:]),
        schedule=HWC["retune"]["schedule"],
        duration=HWC["retune"]["duration_s"],
        out_dir=lambda wc, output: os.path.dirname(output.samples),
    shell:
        "{params.python} -m cpg hw run {params.robot} --mode cpg {params.first_set} {params.param_sets} "
        "--retune '{params.schedule}' --duration {params.duration} --out {params.out_dir} > {log} 2>&1"


rule hardware_closed_loop:
    """The closed-loop controller on the robot, its sensor inputs read on the chip (the physics plant on a virtual robot)."""
    input:
        controller=HWC["closed_loop"]["controller"],
    output:
        run_mcap=f"{HW_DIR}/closed_loop/{{port}}/run.mcap",
        run_rrd=f"{HW_DIR}/closed_loop/{{port}}/run.rrd",
        samples=f"{HW_DIR}/closed_loop/{{port}}/samples.csv",
    log:
        "logs/hardware_closed_loop/{port}.log",
    benchmark:
        "results/benchmarks/hardware_closed_loop/{port}.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: workflow.cores  # one robot: one run at a time
    resources:
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("hardware", "physics"),  # rerun when these config sections change
        python=sys.executable,
        robot=f"--port {{port}} --number-format {HWC['closed_loop']['core_format']} {HW_LINK_OPTIONS} --plant physics",
        duration=HWC["closed_loop"]["duration_s"],
        out_dir=lambda wc, output: os.path.dirname(output.samples),
    shell:
        "{params.python} -m cpg hw run {params.robot} --mode cpg {input.controller} " "--duration {params.duration} --out {params.out_dir} > {log} 2>&1"


rule hardware_faults:
    """A fault-free run, then each fault a robot has on the virtual RedBot's physics plant: detected, recorded, stopped."""
    input:
        controller=HWC["faults"]["controller"],
    output:
        table=f"{HW_DIR}/faults/faults.csv",
    log:
        "logs/hardware_faults/faults.log",
    benchmark:
        "results/benchmarks/hardware_faults/faults.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: workflow.cores  # one virtual robot at a time, in real time
    resources:
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("hardware", "physics"),  # rerun when these config sections change
    script:
        "../scripts/hardware_faults.py"


# Plan vs physics vs robot (issue 23 item 4): Figure 45's controller (physics.validation.dspic.controller, the network
# the thesis ran on the dsPIC) on the virtual RedBot's physics plant, with the right knee mis-scaled as
# physics.validation.knee_fault maps it and without, and the same controller in the contact model alone.
HW3_DIR = f"{HW_DIR}/three"
HW3_CONTROLLER = config["physics"]["validation"]["dspic"]["controller"]
HW3_NETWORKS = str(rules.canonical_networks.output.directory)
HW3_INPUT = depend_on(HW3_CONTROLLER, HW3_NETWORKS)
HW3_KNEE = config["physics"]["validation"]["knee_fault"]
HW3_VARIANTS = {"correct": "", "knee_fault": f"--miscale {HW3_KNEE['joint']}:{HW3_KNEE['commanded_deg']}:{HW3_KNEE['reached_deg']}"}


rule hardware_plant_run:
    """Figure 45's controller on the virtual RedBot's physics plant: correct, or with the mis-scaled knee."""
    input:
        controller=HW3_INPUT,
    output:
        run_mcap=f"{HW3_DIR}/{{variant}}/run.mcap",
        plan_mcap=f"{HW3_DIR}/{{variant}}/plan.mcap",
        samples=f"{HW3_DIR}/{{variant}}/samples.csv",
    log:
        "logs/hardware_plant_run/{variant}.log",
    wildcard_constraints:
        variant="correct|knee_fault",
    conda:
        "../envs/cpg.yaml"
    threads: workflow.cores  # one virtual robot at a time, in real time
    resources:
        mem_mb=2000,
        runtime=30,  # minutes
    params:
        settings=settings("hardware", "physics"),  # rerun when these config sections change
        python=sys.executable,
        robot=f"{HW_ROBOT_OPTIONS} --plant physics",
        fault=lambda wc: HW3_VARIANTS[wc.variant],
        controller=HW3_CONTROLLER,
        duration=HWC["duration_s"],
        out_dir=lambda wc, output: os.path.dirname(output.samples),
    shell:
        "{params.python} -m cpg hw run {params.robot} {params.fault} --mode cpg {params.controller} "
        "--duration {params.duration} --out {params.out_dir} > {log} 2>&1"


rule hardware_physics_only:
    """Figure 45's controller in the contact model alone (`cpg physics`), for the three-way comparison."""
    input:
        controller=HW3_INPUT,
    output:
        mcap=f"{HW3_DIR}/physics/physics.mcap",
    log:
        "logs/hardware_physics_only/physics.log",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,  # minutes
    params:
        settings=settings("physics"),  # rerun when these config sections change
        python=sys.executable,
        controller=HW3_CONTROLLER,
        duration=HWC["duration_s"],
        out_dir=lambda wc, output: os.path.dirname(output.mcap),
    shell:
        "{params.python} -m cpg physics {params.controller} --duration {params.duration} --no-video " "--out {params.out_dir} > {log} 2>&1"


rule hardware_compare_three:
    """Plan, physics and robot of one controller by the standard topics; Figure 45's knee fault through the link."""
    input:
        plan=f"{HW3_DIR}/correct/plan.mcap",
        physics=f"{HW3_DIR}/physics/physics.mcap",
        robot=f"{HW3_DIR}/correct/run.mcap",
        faulty=f"{HW3_DIR}/knee_fault/run.mcap",
    output:
        csv=f"{HW_DIR}/compare_three.csv",
        md=f"{HW_DIR}/compare_three.md",
        figure=f"{HW_DIR}/fig_three.png",
        knee_fault=f"{HW_DIR}/knee_fault_link.json",
    log:
        "logs/hardware_compare_three/compare_three.log",
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,  # minutes
    params:
        settings=settings("hardware", "physics"),  # rerun when these config sections change
    script:
        "../scripts/hardware_compare_three.py"


HW_PHYSICS_RECORDING = (
    ["results/physics/recordings/human_combined_locked.mcap"] if config["physics"]["human"] and "locked" in config["physics"]["readings"] else []
)


rule hardware_compare:
    """Plan vs ADC per joint and mode (the thesis' plots), link statistics, calibration: the report section."""
    input:
        runs=expand(f"{HW_DIR}/{{mode}}/run.mcap", mode=HWC["modes"]),
        plans=expand(f"{HW_DIR}/{{mode}}/plan.mcap", mode=HWC["modes"]),
        calibration=[f"{HW_DIR}/calibration/calibration.yaml"] if HWC["calibrate"] else [],
        # the same controller in the contact model, for the one-period figure of plan, physics and robot
        physics=HW_PHYSICS_RECORDING,
        # issue 23: the closed loop on the chip, the re-tuning run, the fault table
        closed_loop=expand(f"{HW_DIR}/closed_loop/{{port}}/samples.csv", port=HWC["closed_loop"]["ports"]),
        retune=f"{HW_DIR}/retune/samples.csv",
        faults=f"{HW_DIR}/faults/faults.csv",
        # issue 23 item 4: plan, physics and robot of one controller; Figure 45 through the link
        three_csv=rules.hardware_compare_three.output.csv,
        three_knee=rules.hardware_compare_three.output.knee_fault,
        three_figure=rules.hardware_compare_three.output.figure,
    output:
        section=f"{HW_DIR}/section.html",
        summary=f"{HW_DIR}/summary.json",
        figures=[report(f"{HW_DIR}/fig_{mode}.png", caption="../report/hardware.rst", category="Hardware") for mode in HWC["modes"]],
        one_period=[f"{HW_DIR}/fig_one_period.png"] if HW_PHYSICS_RECORDING and "cpg" in HWC["modes"] else [],
    log:
        "logs/hardware_compare/compare.log",
    benchmark:
        "results/benchmarks/hardware_compare/compare.tsv"
    conda:
        "../envs/cpg.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,  # minutes
    params:
        settings=settings("hardware"),  # rerun when these config sections change
    script:
        "../scripts/hardware_section.py"


STAGE_TARGETS += [
    f"{HW_DIR}/compare_three.csv",
    f"{HW_DIR}/summary.json",
    f"{HW_DIR}/retune/run.mcap",
    f"{HW_DIR}/faults/faults.csv",
    *expand(f"{HW_DIR}/closed_loop/{{port}}/run.mcap", port=HWC["closed_loop"]["ports"]),
]
REPORT_SECTIONS.append(f"{HW_DIR}/section.html")
