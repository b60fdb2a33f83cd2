"""The Canonical stage (thesis 13, 16.3): the Canonical application network and its steady-state analysis.

The topologies themselves (wiring, joint mappings) are descriptions in
`cpg.model.topologies`; this module builds the stage's network from the stage-1/2 GA rows
and measures runs of any topology (frequency, onset lags, gait checks).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from cpg.analysis.bursts import burst_onsets, onset_lag_deg
from cpg.analysis.gait import gait_checks
from cpg.errors import UserError
from cpg.model.topologies import Topology, canonical, stage_oscillator
from cpg.readout.angles import run_angles
from cpg.readout.filter import FilterParams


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
