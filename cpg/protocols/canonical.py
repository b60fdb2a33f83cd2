"""The Canonical stage (thesis 13, 16.3): the Canonical application network and its steady-state analysis.

The topologies themselves (wiring, joint mappings) are descriptions in
`cpg.model.topologies`; this module builds the stage's network from the stage-1/2 GA rows
and measures runs of any topology (frequency, onset lags, gait checks).
"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Mapping

import numpy as np

from cpg.analysis.bursts import burst_onsets, burst_shape, onset_lag_deg
from cpg.analysis.gait import fundamental_phase_deg, gait_checks
from cpg.errors import UserError
from cpg.model.topologies import Topology, canonical, stage_oscillator
from cpg.readout.angles import run_angles
from cpg.protocols.controller_design import design_controller, ticks_after
from cpg.protocols.filter_tuning import Window, design_filters
from cpg.robot import pose
from cpg.model.readout import FilterParams


def canonical_application(stage1_row: Mapping[str, float], stage2_row: Mapping[str, float], frequency_hz: float,
                          hip: FilterParams, knee: FilterParams) -> Topology:
    """The thesis' 16.3: stage-1 oscillator and stage-2 p = 90 deg neuron in the Canonical network.

    Oscillators and hip motor neurons are the stage-1 neuron (hip neurons inhibited with
    I12, like the oscillators' partner); the knee neurons are the stage-2 neuron, inhibited
    by the antiphase oscillator with its effective I23 (I23 * I23_scale when the row has a
    scale), which is exactly how PHASES placed it 90 deg after CPG1.
    """
    osc = stage_oscillator(stage1_row, frequency_hz)
    knee_neuron = stage_oscillator(stage2_row, frequency_hz)
    if "I12" not in stage1_row or "I23" not in stage2_row:
        raise UserError(f"{frequency_hz} Hz: stage-1 row needs I12 and stage-2 row needs I23")
    i12 = float(stage1_row["I12"])
    scale = stage2_row.get("I23_scale")
    if scale is None:  # only a missing value means "no scale"; 0 is a scale and NaN an error
        scale = 1.0
    try:
        scale = float(scale)
    except (TypeError, ValueError):
        raise UserError(f"{frequency_hz} Hz: stage-2 row's I23_scale must be a number, got {scale!r}") from None
    if not math.isfinite(scale):
        raise UserError(f"{frequency_hz} Hz: stage-2 row's I23_scale must be finite, got {scale!r}")
    i23 = float(stage2_row["I23"]) * scale
    top = canonical(osc, osc, i12, i12, {"I270": i23}, hip, name=f"canonical_{frequency_hz:g}hz", knee_motor=knee_neuron)
    return top.with_filters(hip, knee)


def analyse(top: Topology, frequency_hz: float, settle_periods: int, check_periods: int, result=None):
    """Simulate a topology and measure it in steady state.

    Returns (run, summary): the `AngleRun` (scaled on t >= settle) and a dict with the
    measured frequency (CPG1 burst onsets), each motor neuron's onset lag against its
    designed value, and `gait_checks` of both legs over `check_periods` whole measured
    periods starting at CPG1's first burst after the settling time. `result` (the
    `SimResult` of an earlier `analyse` of the same network) skips the simulation, so
    other filters can be measured on the same spikes.
    """
    target_period = 1.0 / frequency_hz
    settle = settle_periods * target_period
    run = run_angles(top.network, top.joints, settle + (check_periods + 1.5) * target_period, scale_from_s=settle,
                     result=result)
    h = top.network.h
    steps, neurons = run.result.spikes()
    times = {n: steps[neurons == i] * h for i, n in enumerate(top.network.names)}
    onsets = {n: burst_onsets(t, target_period) for n, t in times.items()}
    cpg1 = onsets["CPG1"][onsets["CPG1"] >= settle]
    if cpg1.size < 2:
        raise UserError(f"{top.network.name}: CPG1 does not oscillate after {settle:.2f} s")
    period = float(np.median(np.diff(cpg1)))
    phases = {}
    for neuron, (leader, expected) in top.expected_phase.items():
        try:
            lag = onset_lag_deg(onsets[neuron], onsets[leader], period, settle)
        except UserError:
            lag = float("nan")
        phases[neuron] = {"leader": leader, "expected_deg": expected, "measured_deg": lag}
    k0 = int(round(cpg1[0] / h))
    k1 = min(k0 + int(round(check_periods * period / h)), run.t.size)
    t = run.t[k0:k1] - run.t[k0]
    checks = {leg: gait_checks(t, run.angles[f"{leg}_hip"][k0:k1], run.angles[f"{leg}_knee"][k0:k1], 1 / period)
              for leg in ("left", "right")}
    return run, {"frequency_hz": 1 / period, "window_start_s": float(run.t[k0]), "window_steps": [k0, k1],
                 "phases": phases, "checks": checks}


# --- the canonical_application rule: table15 vs tuned filters at each frequency ------------------

#: The application's joints, and the joint whose table15 lag each joint's tuned filter copies.
APPLICATION_JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
REFERENCE_OF = {"left_hip": "left_hip", "left_knee": "left_hip", "right_hip": "right_hip", "right_knee": "right_hip"}


def rows_with_phase(stage2, phase_deg: float, path):
    """The stage-2 rows of the knee neurons' phase (a table without a phase_deg column is one phase already)."""
    if "phase_deg" not in stage2.columns:
        return stage2
    rows = stage2[np.isclose(stage2["phase_deg"], phase_deg)]
    if rows.empty:
        raise UserError(f"{path}: no row with phase_deg {phase_deg:g} (config canonical.phase_deg)")
    return rows


def row_at(table, frequency_hz: float, what: str) -> dict:
    """The first row of a stage table at `frequency_hz`, as a dict."""
    match = table[np.isclose(table["frequency_hz"], frequency_hz)]
    if match.empty:
        raise UserError(f"{what}: no row for {frequency_hz} Hz")
    return match.iloc[0].to_dict()


def filter_at(filters, frequency_hz: float, joint: str, path) -> FilterParams:
    """table15's filter of `joint` ("hip" or "knee") at `frequency_hz`."""
    r = filters[np.isclose(filters["frequency_hz"], frequency_hz) & (filters["joint"] == joint)]
    if r.empty:
        raise UserError(f"{path}: no {joint} filter for {frequency_hz} Hz")
    r = r.iloc[0]
    return FilterParams(float(r["fc1_hz"]), float(r["fc2_hz"]), float(r["A"]), float(r["B"]))


def spike_diagnostics(top: Topology, run, result: Mapping, h: float) -> dict:
    """Spike-level reasons for the angle-level knee lag (left leg): onset lag, burst shapes, summed-signal lag."""
    period = 1.0 / result["frequency_hz"]
    k0, k1 = result["window_steps"]
    t = run.t[k0:k1] - run.t[k0]
    steps, neurons = run.result.spikes()
    shape = {n: burst_shape(steps[neurons == top.network.index(n)] * h, period) for n in ("LHF", "LKE")}

    def lag(knee, hip):
        return (fundamental_phase_deg(knee[k0:k1], t, 1 / period) - fundamental_phase_deg(hip[k0:k1], t, 1 / period)) % 360

    return {"knee_onset_lag_deg": result["phases"]["LKE"]["measured_deg"],
            "hip_burst": shape["LHF"], "knee_burst": shape["LKE"],
            "summed_signal_knee_lag_deg": float(lag(run.signals["left_knee"], run.signals["left_hip"]))}


def application_at(stage1_row: Mapping, stage2_row: Mapping, frequency_hz: float, hip15: FilterParams,
                   knee15: FilterParams, cfg: Mapping, grid, tick_s: float):
    """The Canonical application at one frequency with table15's filters and with filters tuned on its spikes.

    Returns (runs, summary): runs maps "table15" / "tuned" to (topology, `AngleRun`, `analyse` result)
    on the same spikes; summary is the frequency's entry of application.json (both sets' checks
    and filters, the spike diagnostics, each joint's target lag). `cfg` is the config's
    ``canonical`` section, `grid` a `FilterGrid`.
    """
    f = frequency_hz
    top15 = canonical_application(stage1_row, stage2_row, f, hip15, knee15)
    run15, res15 = analyse(top15, f, cfg["settle_periods"], cfg["check_periods"])
    h = top15.network.h
    k0, k1 = res15["window_steps"]
    window = Window(int(round(cfg["settle_periods"] / f / h)), k0, k1, h, res15["frequency_hz"], int(round(tick_s / h)))
    design = design_filters(run15, top15.network.names, top15.joints.joints, REFERENCE_OF,
                            {"left_hip": hip15, "right_hip": hip15}, grid, window)
    top_tuned = top15.with_joint_filters({j: d["tuned"].params for j, d in design.items()})
    run_tuned, res_tuned = analyse(top_tuned, f, cfg["settle_periods"], cfg["check_periods"], result=run15.result)
    runs = {"table15": (top15, run15, res15), "tuned": (top_tuned, run_tuned, res_tuned)}
    by_filters = {}
    for label, (top, run, res) in runs.items():
        ripple_of = {j: design[j]["current" if label == "table15" else "tuned"] for j in APPLICATION_JOINTS}
        by_filters[label] = {**res, "checks": {leg: asdict(c) for leg, c in res["checks"].items()},
                             "filters": {j: ripple_of[j].to_dict() for j in APPLICATION_JOINTS}}
    summary = {"by_filters": by_filters, "diagnostics": spike_diagnostics(top15, run15, res15, h),
               "target_lag_deg": {j: d["target_lag_deg"] for j, d in design.items()}}
    return runs, summary


# --- the written controllers of both Canonical rules (canonical_networks, canonical_application) ---

def settled_controller(top: Topology, run, window_start_s: float, frequency_hz: float, settle_periods: float,
                       limits, tick_s: float, name: str, provenance: Mapping):
    """A topology's controller file from its analysed run: its filters, scaled on the run after
    `settle_periods` periods, starting at the measured window (`cpg.protocols.controller_design`)."""
    k_settle = int(round(settle_periods / frequency_hz / top.network.h))
    return design_controller(top.network, top.joints, limits, (k_settle, run.t.size), ticks_after(window_start_s, tick_s),
                             servo_tick_s=tick_s, name=name, provenance=dict(provenance))


def played_pose(played, joint_names, geometry, n_ticks: int | None = None):
    """Both legs' poses over the first `n_ticks` ticks (all without it) of a controller run, for the GIF."""
    return pose(*(played.commands_deg[:n_ticks, list(joint_names).index(j)] for j in APPLICATION_JOINTS), geometry)
