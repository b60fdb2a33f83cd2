"""The half-centre stage's runs (rule half_centre_runs, thesis chapters 7.2-7.3, 9.1-9.2, 10.1-10.2):
each returns the numbers of results/half_centre/runs.json and the runs its figures and recordings
show; `run_stage` runs them all and records the shown ones, the workflow script only plots them
(figures sit above this layer).

The thesis' reported numbers come from data/thesis/table04_ifa2_test.csv (`reported_*` columns,
Table 6 and Figures 18-20), not from constants here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.io.tables import read_table
from cpg.model.network import Network
from cpg.protocols.half_centre import (
    HCOCycles, RK4Check, SteppedRun, hco_cycles, rk4_check, stepped_input_run, table04_networks, table07_network,
    table11_neurons,
)
from cpg.record import Recorder, record_simulation, run_metadata
from cpg.sim.kernel import SimResult, simulate

#: table11 column of the tonic input between t_on and t_off, as printed (Appendix 1)
TABLE11_A_ON = "a_0p5_to_2p5s"
#: table04 columns of the thesis' reported plain-IFA behaviour (Table 6; Figures 18-20)
REPORTED_IFA = {"steady_hz": "reported_steady_hz", "start_below_hz": "reported_start_below_hz",
                "steady_from_s": "reported_steady_from_s"}

Log = Callable[[str], None]


def thesis_ifa(table04: str | Path) -> dict[str, float]:
    """The thesis' plain-IFA half-centre as reported: starts just below `start_below_hz`, settles
    at `steady_hz` from about `steady_from_s` (table04's IFA row)."""
    df = read_table(table04, ("model",) + tuple(REPORTED_IFA.values()), text=("model",)).set_index("model")
    if "IFA" not in df.index:
        raise UserError(f"{table04}: no IFA row (column 'model')")
    row = df.loc["IFA"]
    for column in REPORTED_IFA.values():
        if not np.isfinite(row[column]):
            raise UserError(f"{table04}: IFA row, column {column!r}: empty, but the report compares with it")
    return {key: float(row[column]) for key, column in REPORTED_IFA.items()}


def rk4_run(rk4: Mapping, log: Log) -> tuple[dict, RK4Check]:
    """The RK4 check (7.2: dx/dt = x against e^t): (its summary, the check for the figure)."""
    check = rk4_check(rk4["t_end_s"], rk4["h"])
    log(f"RK4 check: x(1) = {check.x[-1]!r}, e = {check.exact[-1]!r}, max relative error {check.max_rel_error:.3g}")
    return {"x_end": float(check.x[-1]), "exact_end": float(check.exact[-1]),
            "max_abs_error": check.max_abs_error, "max_rel_error": check.max_rel_error}, check


def record_stepped_run(run: SteppedRun, name: str, mcap: Path, rrd: Path, metadata: Mapping[str, str]) -> None:
    """One single-neuron demo as a recording: its spikes, v and g traces and the input a."""
    spikes = run.spike_times()
    with Recorder(mcap, rrd, metadata=metadata) as rec:
        rec.log_spikes(spikes, np.zeros(len(spikes), dtype=int), [name])
        rec.log_traces(run.t, run.result.v[0], run.result.g[0], [name])
        rec.log_scalars(run.t, "input", {"a": run.a})


def cycles_summary(cy: HCOCycles, res: SimResult) -> dict:
    """One half-centre run's cycle frequencies, steady state, phases and extremes (runs.json)."""
    return {
        "frequency_hz": cy.frequency_hz.tolist(), "onsets_s": cy.onsets_s.tolist(),
        "first_hz": cy.first_hz, "steady_hz": cy.steady_hz, "steady_from_s": cy.steady_from_s,
        "phase_deg": cy.phase_deg.tolist(), "v_min": float(res.v.min()), "g_max": float(res.g.max()),
        "spikes": [int(res.raster[0, :, i].sum()) for i in range(res.raster.shape[2])],
        "period_steps": np.rint(np.diff(cy.onsets_s) / res.h).astype(int).tolist(),
    }


def single_neuron_demos(sn: Mapping, integrator: str, log: Log) -> tuple[dict, dict[str, SteppedRun]]:
    """table11's neurons stepped 0 -> a_on -> 0 (7.3, Figures 14-15), at the configured a_on and at
    the printed one: (summary per neuron, the configured runs keyed by name)."""
    printed_a_on = read_table(sn["table"], ("demo", TABLE11_A_ON), text=("demo",)).set_index("demo")[TABLE11_A_ON].astype(float)
    step = {"t_on": sn["t_on_s"], "t_off": sn["t_off_s"], "duration": sn["duration_s"], "integrator": integrator}
    summary, runs = {}, {}
    for name, neuron in table11_neurons(sn["table"]).items():
        printed = stepped_input_run(neuron, printed_a_on[name], **step)
        run = stepped_input_run(neuron, sn["a_on"], **step)
        runs[name] = run
        spikes = run.spike_times()
        isi = np.diff(spikes)
        summary[name] = {
            "a_on": sn["a_on"], "spikes": int(len(spikes)), "printed_a_on": float(printed_a_on[name]),
            "b": float(neuron.b), "vthresh": float(neuron.vthresh),
            "spikes_with_printed_a_on": int(len(printed.spike_times())),
            "first_isi_s": float(isi[0]) if len(isi) else None, "last_isi_s": float(isi[-1]) if len(isi) else None,
            "g_max": float(run.result.g.max()), "v_max": float(run.result.v.max()),
        }
        log(f"single neuron {name}: a_on {sn['a_on']:g}: {len(spikes)} spikes, g max {run.result.g.max():.4f} "
            f"(printed a_on {printed_a_on[name]:g}: {len(printed.spike_times())} spikes)")
    return summary, runs


@dataclass(frozen=True)
class Shown:
    """A run a figure or recording shows: its network, result and cycles."""

    net: Network
    res: SimResult
    cycles: HCOCycles


def table04_runs(t4: Mapping, integrators: Sequence[str], log: Log) -> tuple[dict, dict, dict[str, Shown]]:
    """table04's IFA and IFA2 half-centres with every integrator, and plain IFA at the ends of
    ginc's rounding interval: (summary, ginc-variant summary, runs keyed "model, integrator")."""
    summary, shown = {}, {}
    for integrator in integrators:
        for model, net in table04_networks(t4["table"], integrator).items():
            res = simulate(net, t4["duration_s"], traces=True)
            cy = hco_cycles(res.raster[0], net.h, t4["steady_tolerance"])
            summary[f"{model}/{integrator}"] = cycles_summary(cy, res)
            shown[f"{model}, {integrator}"] = Shown(net, res, cy)
            log(f"table04 {model} ({integrator}): cycle frequencies {np.round(cy.frequency_hz, 4).tolist()} Hz, "
                f"steady from {cy.steady_from_s:.3f} s, v min {res.v.min():.3f}")
    variants = {}
    ifa = table04_networks(t4["table"], integrators[0])["IFA"]
    for ginc in t4["ginc_variants"]:
        net = replace(ifa, neurons=tuple(replace(n, ginc=float(ginc)) for n in ifa.neurons), name=f"table04_IFA_ginc{ginc:g}")
        res = simulate(net, t4["duration_s"], traces=True)
        cy = hco_cycles(res.raster[0], net.h, t4["steady_tolerance"])
        variants[repr(float(ginc))] = cycles_summary(cy, res)
        log(f"table04 IFA with ginc {ginc:g}: cycle frequencies {np.round(cy.frequency_hz, 4).tolist()} Hz, "
            f"steady from {cy.steady_from_s:.3f} s")
    return summary, variants, shown


def table07_runs(t7: Mapping, integrators: Sequence[str], log: Log) -> tuple[dict, dict[str, Shown]]:
    """table07's 1.5 Hz half-centre with every integrator, with CPG1's spikes per burst."""
    summary, shown = {}, {}
    for integrator in integrators:
        net = table07_network(t7["table"], integrator)
        res = simulate(net, t7["duration_s"], traces=True)
        cy = hco_cycles(res.raster[0], net.h, t7["steady_tolerance"])
        steps = np.flatnonzero(res.raster[0, :, 0])
        per_burst = np.diff(np.searchsorted(steps * net.h, cy.onsets_s)).tolist()
        summary[integrator] = {**cycles_summary(cy, res), "cpg1_spikes_per_burst": per_burst}
        shown[integrator] = Shown(net, res, cy)
        log(f"table07 ({integrator}): cycle frequencies {np.round(cy.frequency_hz, 4).tolist()} Hz, CPG1 spikes per burst {per_burst}")
    return summary, shown


@dataclass(frozen=True)
class StageRuns:
    """Every run of the stage: runs.json's numbers and the runs its figures show."""

    summary: dict
    rk4: RK4Check
    single_neuron: dict[str, SteppedRun]
    table04: dict[str, Shown]
    table07: dict[str, Shown]


def run_stage(config: Mapping, recordings: Path, log: Log) -> StageRuns:
    """The stage's runs in the thesis' order (RK4 check, single-neuron demos, table04, table07) from the pipeline
    config, each run a figure shows recorded (MCAP + rerun) in `recordings` with the first integrator of
    `half_centre.integrators` (the one the figures show)."""
    cfg = config["half_centre"]
    integrators = cfg["integrators"]
    main = integrators[0]
    recordings.mkdir(parents=True, exist_ok=True)

    def meta(run: str, **extra) -> dict:
        return run_metadata(stage="half_centre", config=config, extra={"run": run, **extra})

    def record(shown: Shown, run: str) -> None:
        record_simulation(shown.res, shown.net, recordings / f"{run}.mcap", recordings / f"{run}.rrd", stage="half_centre", metadata=meta(run))

    summary = {"integrators": integrators, "thesis_ifa": thesis_ifa(cfg["table04"]["table"])}
    summary["rk4"], check = rk4_run(cfg["rk4"], log)
    sn = cfg["single_neuron"]
    summary["single_neuron"], demos = single_neuron_demos(sn, main, log)
    for name, run in demos.items():
        record_stepped_run(run, name, recordings / f"single_{name}.mcap", recordings / f"single_{name}.rrd", meta(f"single_{name}", a_on=sn["a_on"]))
    summary["table04"], summary["table04_ginc_variants"], hco = table04_runs(cfg["table04"], integrators, log)
    for model in ("IFA", "IFA2"):
        record(hco[f"{model}, {main}"], f"table04_{model}")
    summary["table07"], hco7 = table07_runs(cfg["table07"], integrators, log)
    record(hco7[main], "table07_hco_1p5hz")
    return StageRuns(summary, check, demos, hco, hco7)
