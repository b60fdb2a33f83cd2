"""cpg.protocols.human.results and .report: what the human_controller rule measures and writes."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.gait import GaitCycle
from cpg.protocols.controller_design import Limits
from cpg.protocols.human import (
    GENE_NAMES, MOTOR_NEURONS, ControllerFitness, combined_controller, controller_from_record, load_initial_genes,
    load_run_records, load_table07, make_target,
)
from cpg.sections.human import comparison_rows, gene_rows, prune_rows, statistics_rows, thesis_shares
from cpg.sim.kernel import simulate
from cpg.protocols.human.results import FINAL, START, THESIS_PROTOCOL, combined_design, joint_result

ROOT = Path(__file__).resolve().parents[1]
THESIS_ROWS = pd.DataFrame({
    "controller": ["hip", "knee"], "surviving_neurons": ["CPG3;CPG6", "CPG4"], "summer_share_pct": ["60;40", "100"],
    "signs": ["+;-", "-"], "final_mse_deg2": [7.0, 9.0], "max_generations": [20, 20], "stop_below_deg2": [7.5, 7.5],
    "samples_per_period": [67, 67],
}).set_index("controller")
CFG = {"refine": {"threshold_deg2": 5.0}, "threshold_deg2": 7.5, "max_generations": 20}


@pytest.fixture(scope="module")
def setting():
    hco = load_table07(ROOT / "data" / "thesis" / "table07_hco_1p5hz.csv", t_reset=0.3)
    phase = np.arange(100) / 100
    cycle = GaitCycle(phase=phase, stride_s=1.2, angles={
        "left_hip_deg": 20 * np.sin(2 * np.pi * phase), "left_knee_deg": 150 + 20 * np.cos(2 * np.pi * phase),
        "right_hip_deg": -20 * np.sin(2 * np.pi * phase), "right_knee_deg": 150 - 20 * np.cos(2 * np.pi * phase)})
    targets = {j: make_target(cycle, "left", j, 1.5, 0.01) for j in ("hip", "knee")}
    initial = load_initial_genes(ROOT / "data" / "thesis" / "table16_human_controller.csv")
    return hco, targets, initial


def record(joint, target, genes, survivors, mse_pruned=6.0, mse_final=4.0, rounds=()):
    stage = {"genes": dict(zip(GENE_NAMES, map(float, genes))), "survivors": list(survivors), "generations": 3}
    return {"joint": joint, "range_deg": list(target.range_deg), "final": "refined",
            "evolved": {**stage, "mse_deg2": 8.0}, "pruned": {**stage, "mse_deg2": mse_pruned},
            "refined": {**stage, "mse_deg2": mse_final}, "prune_rounds": list(rounds)}


def test_joint_result_reruns_the_recorded_network(setting):
    hco, targets, initial = setting
    res = joint_result(hco, record("hip", targets["hip"], initial, MOTOR_NEURONS), targets["hip"], initial)
    # the record holds the table16 genes with all survivors: start, thesis protocol and final are one network
    np.testing.assert_array_equal(res.curves[START], res.curves[FINAL])
    np.testing.assert_array_equal(res.curves[THESIS_PROTOCOL], res.curves[FINAL])
    assert res.mses[START] == pytest.approx(float(ControllerFitness(hco, targets["hip"])(initial)[0]))
    assert res.mses[FINAL] == 4.0 and res.mses[THESIS_PROTOCOL] == 6.0  # the recorded numbers, not re-measured
    assert sum(res.shares.values()) == pytest.approx(1.0)
    assert res.spike_run[2] == ["CPG1", "CPG2", *MOTOR_NEURONS]


def test_combined_left_leg_scores_what_the_fitness_scored(setting):
    """The combined network's left leg spikes as the separate networks did and is scaled with the fitness' gains."""
    hco, targets, initial = setting
    wide = Limits({"hip": (-90.0, 90.0), "knee": (0.0, 360.0)})  # no clamping: compare the readout itself
    records = {j: record(j, targets[j], initial, MOTOR_NEURONS) for j in ("hip", "knee")}
    ctl = combined_controller(hco, [controller_from_record(records[j]) for j in ("hip", "knee")], wide, 0.02, None)
    design = combined_design(ctl, targets, 1 / 1.5, 3)
    for j in ("hip", "knee"):
        fitness = float(ControllerFitness(hco, targets[j])(initial)[0])
        assert design.left_mse[j] == pytest.approx(fitness, rel=1e-9)
    # the right leg is the left leg's network driven by CPG2, so it follows half the oscillator's own
    # period later (343 steps for table07's, not 2 x 167 = round(T/h)); measured here from CPG1's spikes with a gap rule
    h = ctl.network.h
    cpg1 = np.flatnonzero(simulate(ctl.network, 3 / 1.5).raster[0, :, ctl.network.index("CPG1")])
    onsets = cpg1[np.r_[True, np.diff(cpg1) * h > 0.1]]
    own_period = int(np.median(np.diff(onsets)))
    assert design.legs.shift_steps in (own_period // 2, (own_period + 1) // 2)


def test_comparison_rows_judge_against_the_thesis(setting):
    _, targets, initial = setting
    records = {"hip": record("hip", targets["hip"], initial, ["CPG3"], mse_pruned=6.9, mse_final=4.9),
               "knee": record("knee", targets["knee"], initial, ["CPG4", "CPG5"], mse_pruned=9.1, mse_final=5.1)}
    rows = {r["quantity"]: r for r in comparison_rows(THESIS_ROWS, records, targets, CFG)}
    assert rows["hip MSE, thesis protocol"]["match"] == "yes" and rows["knee MSE, thesis protocol"]["match"] == "no"
    assert rows["hip MSE, refined (beyond)"]["match"] == "yes" and rows["knee MSE, refined (beyond)"]["match"] == "no"
    assert rows["hip neurons kept, thesis protocol"]["match"] == "yes"  # 1 <= 2
    assert rows["knee neurons kept, thesis protocol"]["match"] == "no"  # 2 > 1
    assert rows["hip samples compared per period"]["ours"] == 67
    genes = gene_rows(records)
    assert [g["gene"] for g in genes] == list(GENE_NAMES) and genes[0]["hip final"] == initial[0]


def test_thesis_shares_prune_rows_and_statistics():
    shares = thesis_shares(THESIS_ROWS)
    assert shares == {"hip": {"CPG3": (60.0, "+"), "CPG6": (40.0, "-")}, "knee": {"CPG4": (100.0, "-")}}
    rnd = {"round": 1, "removed": ["CPG4", "CPG5"], "mse_before_deg2": 5.0, "mse_removed_deg2": 9.0,
           "mse_after_deg2": 6.0, "generations": 4, "accepted": False}
    rows = prune_rows({"hip": {"prune_rounds": [rnd]}, "knee": {"prune_rounds": []}})
    assert rows == [{"joint": "hip", "round": 1, "removed": "CPG4, CPG5", "MSE before": 5.0,
                     "MSE removed, not re-optimised": 9.0, "MSE re-optimised": 6.0, "generations": 4, "kept": "no"}]
    stats = pd.DataFrame({"joint": ["hip"] * 3 + ["knee"] * 2, "thesis_protocol_mse_deg2": [6.0, 7.0, 8.0, 9.0, 10.0],
                          "final_mse_deg2": [4.0, 4.5, 6.0, 5.5, 4.0], "thesis_protocol_neurons": [2, 2, 3, 1, 1],
                          "final_neurons": [2, 2, 2, 1, 1]})
    agg = {r["joint"]: r for r in statistics_rows(stats, THESIS_ROWS, 5.0)}
    assert agg["hip"]["≤ thesis"] == "2/3" and agg["knee"]["≤ thesis"] == "1/2"
    assert agg["hip"]["refined < goal"] == "2/3" and agg["knee"]["refined < goal"] == "1/2"
    assert agg["hip"]["thesis protocol MSE median"] == 7.0 and agg["hip"]["seeds"] == 3


def test_load_run_records_keys_by_joint(tmp_path):
    for j in ("knee", "hip"):
        (tmp_path / f"{j}.json").write_text(json.dumps({"joint": j, "x": 1}))
    assert set(load_run_records(sorted(tmp_path.glob("*.json")))) == {"hip", "knee"}
