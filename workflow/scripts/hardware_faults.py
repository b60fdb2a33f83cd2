"""Rule hardware_faults: a fault-free run, then each fault a robot has, on the virtual RedBot's physics plant
(cpg.hardware.fault_runs); faults.csv is the table of what each did and how it was detected."""

from pathlib import Path

from cpg.hardware.fault_runs import default_faults, fault_suite
from cpg.hardware.virtual import make_physics_plant
from cpg.pipeline import setup

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["hardware"]
f = cfg["faults"]
target = "m3" if cfg["port"] == "qemu" else "host"  # faults are injected into a virtual robot: a real port runs the host build
results = fault_suite(Path(smk.input.controller), default_faults(f["onset_s"], f["seed"]), f["duration_s"],
                      Path(smk.output.table).parent, target=target, make_plant=lambda: make_physics_plant(physics=smk.config["physics"]))
for r in results:
    log(f"{r.fault}: detected {r.detected} as {r.detected_as!r} after {r.latency_s:.2f} s; {r.end_state}")
