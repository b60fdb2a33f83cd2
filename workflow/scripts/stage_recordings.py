"""Rules stage1_frequency_record / stage2_phase_record: best network of every target -> MCAP + .rrd."""

from pathlib import Path

import pandas as pd

from cpg.sim.kernel import simulate
from cpg.search.objectives import STAGE1_GENES, STAGE2_GENES, stage1_network, stage2_network
from cpg.pipeline import setup
from cpg.record import record_simulation, run_metadata
from cpg.protocols.sweeps import STAGE1_COLUMNS, STAGE2_COLUMNS, oscillator_for, oscillators_from_table
from cpg.io.tables import read_table

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config
stage = smk.params.stage
periods = float(cfg["recording"]["periods"])
net_kw = dict(h=cfg["stage1"]["h_s"], integrator=cfg["stage1"]["integrator"])
out = Path(smk.output.directory)
out.mkdir(parents=True, exist_ok=True)
stage1 = pd.concat([read_table(p, STAGE1_COLUMNS) for p in (smk.input.table, smk.input.extra)], ignore_index=True)
oscillators = oscillators_from_table(stage1)


def label(x: float) -> str:
    return f"{x:.2f}".replace(".", "p")


def record(net, name: str, duration: float, extra: dict) -> None:
    result = simulate(net, duration, traces=True)
    meta = run_metadata(stage, cfg, int(cfg["seed"]), extra)
    record_simulation(result, net, out / f"{name}.mcap", out / f"{name}.rrd", stage=stage, metadata=meta)


if stage == "stage1_frequency":
    for row in stage1.itertuples(index=False):
        genes = [getattr(row, g) for g in STAGE1_GENES]
        f = float(row.frequency_hz)
        record(stage1_network(genes, f, **net_kw), f"f{label(f)}hz", periods / f, {"frequency_hz": repr(f)})
else:
    for path in smk.input.sweeps:
        sweep = Path(path).stem
        (out / sweep).mkdir(exist_ok=True)
        for row in read_table(path, STAGE2_COLUMNS).itertuples(index=False):
            f, p = float(row.frequency_hz), float(row.phase_deg)
            net = stage2_network(oscillator_for(oscillators, f), [getattr(row, g) for g in STAGE2_GENES], f,
                                 float(row.I23_scale), **net_kw)
            record(net, f"{sweep}/f{label(f)}hz_p{label(p)}deg", periods / f,
                   {"frequency_hz": repr(f), "phase_deg": repr(p), "sweep": sweep})
log(f"recordings written to {out}")
