"""The controller description and its instances: backends agree, stepping equals batching."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.errors import UserError
from cpg.model.controller import Controller, JointReadout, controller_from_dict, load_controller, save_controller
from cpg.model.network import Connection, Network, NetworkError, Neuron, load_network
from cpg.protocols.controller_design import Limits, batch_run, design_controller, measure_startup
from cpg.model.readout import joint_mapping_from_dict
from cpg.model.readout import FilterParams
from cpg.sim.backends import make_instance
from test_kernel_vs_oracle import random_network

ROOT = Path(__file__).resolve().parents[1]
HCO = load_network(ROOT / "examples" / "half_centre.yaml")
MAPPING = joint_mapping_from_dict({"joints": [
    {"name": "left_hip", "terms": {"CPG1": 1, "CPG2": -1}, "range_deg": [-10, 35],
     "filter": {"fc1": 15, "fc2": 2, "A": 140, "B": 15}},
    {"name": "left_knee", "terms": {"CPG2": 1}, "range_deg": [120, 180], "filter": {"fc1": 15, "fc2": 1}},
]})
LIMITS = Limits({"hip": (-45.0, 45.0), "knee": (120.0, 180.0)})


def hco_controller(warm_ticks=None):
    return design_controller(HCO, MAPPING, LIMITS, (1000, 3000), warm_ticks)


def test_limits_widen_only_where_the_design_range_needs_it():
    assert LIMITS.of("left_knee", (110.0, 175.0)) == (110.0, 180.0)
    assert LIMITS.of("right_hip", (-10.0, 35.0)) == (-45.0, 45.0)
    with pytest.raises(UserError, match="no joint limits for kind 'ankle'"):
        LIMITS.of("left_ankle", (0.0, 1.0))


def random_controller(seed: int) -> Controller:
    """A random network of the thesis' magnitudes with a random readout on a random subset."""
    rng = np.random.default_rng(seed)
    while True:  # draw until the network passes the loader's checks (e.g. RK4's stability bound)
        neurons, links = random_network(rng)
        names = [f"N{i}" for i in range(len(neurons))]
        try:
            net = Network(tuple(Neuron(names[i], **p) for i, p in enumerate(neurons)),
                          tuple(Connection(names[s], names[t], w) for s, t, w in links),
                          order=("gauss-seidel", "jacobi")[seed % 2], integrator=("split", "joint")[(seed // 2) % 2])
            break
        except NetworkError:
            continue
    joints = []
    for k in range(int(rng.integers(1, 4))):
        chosen = rng.choice(len(names), size=int(rng.integers(1, len(names) + 1)), replace=False)
        terms = tuple((names[i], float(rng.uniform(-2, 2))) for i in chosen)
        flt = FilterParams(float(rng.uniform(5, 40)), float(rng.uniform(0.3, 5)), float(rng.uniform(0, 200)),
                           float(rng.uniform(-5, 20)))
        joints.append(JointReadout(f"j{k}_hip", terms, flt, (-10.0, 35.0), float(rng.uniform(0.01, 1)),
                                   float(rng.uniform(0.01, 1)), (-20.0, 30.0)))
    return Controller(net, tuple(joints), name=f"random{seed}")


@pytest.mark.parametrize("seed", range(8))
def test_reference_and_numba_backends_agree_bit_for_bit(seed):
    ctl = random_controller(seed)
    try:
        ref = make_instance(ctl, "reference").run(20)
    except UserError as exc:  # a random network may diverge: then both backends must say so
        with pytest.raises(UserError, match="diverged"):
            make_instance(ctl, "numba").run(20)
        assert "diverged" in str(exc)
        return
    fast = make_instance(ctl, "numba").run(20)
    np.testing.assert_array_equal(ref.raster, fast.raster)
    np.testing.assert_array_equal(ref.angles_deg, fast.angles_deg)
    np.testing.assert_array_equal(ref.commands_deg, fast.commands_deg)


def test_stepping_equals_the_batched_run():
    ctl = hco_controller()  # limits narrower than the calibrated range, so that they bite
    ctl = replace(ctl, joints=(replace(ctl.joints[0], limits_deg=(-5.0, 30.0)),
                               replace(ctl.joints[1], limits_deg=(130.0, 170.0))))
    inst = make_instance(ctl, "numba")
    ticks = [inst.tick() for _ in range(400)]
    batch = batch_run(ctl, 400 * ctl.steps_per_tick)
    np.testing.assert_array_equal(np.concatenate([t.spikes for t in ticks]), batch.raster)
    S = ctl.steps_per_tick
    for k, joint in enumerate(ctl.joints):
        at_ticks = batch.angles_deg[joint.name][S - 1::S]
        np.testing.assert_array_equal([t.angles_deg[k] for t in ticks], at_ticks)
        expected = np.clip(at_ticks, *joint.limits_deg)
        commands = np.array([t.commands_deg[k] for t in ticks])
        np.testing.assert_array_equal(commands, expected)
        assert commands.min() >= joint.limits_deg[0] and commands.max() <= joint.limits_deg[1]
        # the narrowed limits do bite, and every bite is counted
        clamped = np.array([t.clamped[k] for t in ticks])
        assert clamped.sum() == np.count_nonzero(at_ticks != expected) > 0
    assert inst.clamped_total.sum() == sum(t.clamped.sum() for t in ticks)


def test_state_round_trip_and_reset():
    inst = make_instance(hco_controller(), "numba")
    first = inst.run(100)
    saved = inst.state()
    a = inst.run(100)
    inst.restore(saved)
    b = inst.run(100)
    np.testing.assert_array_equal(a.commands_deg, b.commands_deg)
    np.testing.assert_array_equal(a.raster, b.raster)
    inst.reset()
    np.testing.assert_array_equal(inst.run(100).commands_deg, first.commands_deg)


def test_warm_start_continues_the_design_run_and_survives_the_file():
    cold = make_instance(hco_controller(), "numba").run(300)
    warm = hco_controller(warm_ticks=120)
    assert warm.startup == "warm" and warm.state.step == 120 * warm.steps_per_tick
    continued = make_instance(warm, "numba").run(180)
    np.testing.assert_array_equal(continued.commands_deg, cold.commands_deg[120:])
    np.testing.assert_array_equal(continued.raster, cold.raster[120 * warm.steps_per_tick:])


def test_file_round_trip_is_exact(tmp_path):
    ctl = hco_controller(warm_ticks=60)
    save_controller(ctl, tmp_path / "c.yaml")
    back = load_controller(tmp_path / "c.yaml")
    assert back.to_dict() == ctl.to_dict()
    np.testing.assert_array_equal(make_instance(back, "reference").run(50).commands_deg,
                                  make_instance(ctl, "numba").run(50).commands_deg)


@pytest.mark.parametrize("seed", range(4))
def test_float32_numba_equals_the_float32_reference(seed):
    ctl = random_controller(seed)
    ref = make_instance(ctl, "reference", "float32").run(20)  # these four seeds stay finite in float32
    fast = make_instance(ctl, "numba", "float32").run(20)
    assert fast.commands_deg.dtype == np.float32
    np.testing.assert_array_equal(ref.raster, fast.raster)
    np.testing.assert_array_equal(ref.commands_deg, fast.commands_deg)


def test_float32_overflow_is_reported_by_both_backends_at_the_same_update():
    """Constructed: a = 3e38 fits float32, but RK4's k1 + 2 k2 + 2 k3 + k4 = 6a = 1.8e39 does not (float64 is fine)."""
    net = Network((Neuron("N0", vthresh=1e38, a=3e38, b=0.0, ginc=0.0, d=0.0, tau=1.0),))
    ctl = Controller(net, (JointReadout("j0_hip", (("N0", 1.0),), FilterParams(15, 2, 0, 0), (-10.0, 35.0), 0.5, 0.5,
                                        (-20.0, 30.0)),), name="overflow")
    for backend in ("reference", "numba"):
        assert np.isfinite(make_instance(ctl, backend, "float64").run(20).commands_deg).all()
        with np.errstate(over="ignore"), pytest.raises(UserError, match="'overflow': N0 diverged at update 0 "):
            make_instance(ctl, backend, "float32").run(20)


def test_float32_stays_close_to_float64():
    ctl = hco_controller(warm_ticks=100)
    f64 = make_instance(ctl, "reference", "float64").run(250)
    f32 = make_instance(ctl, "numba", "float32").run(250)
    assert f32.commands_deg.dtype == np.float32
    diff = np.abs(f32.commands_deg.astype(np.float64) - f64.commands_deg)
    # the half-centre's spikes are robust to rounding; the angle error is rounding-level
    assert (f32.raster == f64.raster).mean() > 0.999
    assert 0 < diff.max() < 0.05


def test_cold_start_transient_is_measured():
    m = measure_startup(hco_controller(warm_ticks=100), 300)
    assert m.warm_clamped == {"left_hip": 0, "left_knee": 0}
    assert m.cold_settling_s > 0  # the half-centre's first burst overshoots the hip's range


def _with(data, path, value):
    data = {**data}
    node = data
    for key in path[:-1]:
        node[key] = dict(node[key]) if isinstance(node[key], dict) else list(node[key])
        node = node[key]
    node[path[-1]] = value
    return data


@pytest.mark.parametrize("path,value,message", [
    (("format_version",), 7, "format_version 7 is not supported"),
    (("servo_tick_s",), 0.021, "whole number"),
    (("startup",), {"policy": "warm"}, "needs a recorded state"),
    (("startup",), {"policy": "hot"}, "startup policy 'hot'"),
    (("readout", "joints"), [], "non-empty list 'joints'"),
    (("network", "neurons"), "x", "'neurons' must be a list"),
    (("surprise",), 1, "unknown top-level key"),
])
def test_bad_controller_files_get_one_line_errors(path, value, message):
    data = hco_controller().to_dict()
    with pytest.raises(UserError, match=message) as err:
        controller_from_dict(_with(data, path, value), "c.yaml")
    assert "\n" not in str(err.value)


def test_bad_joint_and_backend_requests():
    data = hco_controller().to_dict()
    joint = dict(data["readout"]["joints"][0], scale={"positive": 0.0, "negative": 1.0})
    with pytest.raises(UserError, match="divisors must be > 0"):
        controller_from_dict(_with(data, ("readout", "joints"), [joint]), "c.yaml")
    joint = dict(data["readout"]["joints"][0], terms={"CPG9": 1.0})
    with pytest.raises(UserError, match="'CPG9', which is not in the network"):
        controller_from_dict(_with(data, ("readout", "joints"), [joint]), "c.yaml")
    with pytest.raises(UserError, match="unknown backend"):
        make_instance(hco_controller(), "gpu")
    with pytest.raises(UserError, match="backend 'numba' has no dtype 'fixed'"):
        make_instance(hco_controller(), "numba", "fixed")


def test_cpg_angles_reproduces_an_instance_run_from_the_file(tmp_path):
    ctl = hco_controller(warm_ticks=80)
    save_controller(ctl, tmp_path / "c.yaml")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "cpg", "angles", str(tmp_path / "c.yaml"), "--duration", "3",
                           "--out", str(out), "--no-record"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "angles.csv")
    expected = make_instance(ctl, "numba").run(150)
    assert list(table.columns) == ["tick", "time_s", "left_hip_deg", "left_knee_deg"]
    np.testing.assert_array_equal(table[["left_hip_deg", "left_knee_deg"]].to_numpy(), expected.commands_deg)
    spikes = pd.read_csv(out / "spikes.csv")
    steps, neurons = expected.spikes()
    np.testing.assert_array_equal(spikes["step"], steps)
    assert list(spikes["neuron"]) == [ctl.network.names[i] for i in neurons]


def test_changing_one_readout_field_changes_the_controller():
    ctl = hco_controller()
    other = replace(ctl, joints=(replace(ctl.joints[0], positive=ctl.joints[0].positive * 2), ctl.joints[1]))
    a, b = make_instance(ctl, "numba").run(200), make_instance(other, "numba").run(200)
    np.testing.assert_array_equal(a.raster, b.raster)
    assert not np.array_equal(a.commands_deg[:, 0], b.commands_deg[:, 0])
    np.testing.assert_array_equal(a.commands_deg[:, 1], b.commands_deg[:, 1])


def test_table_check_finds_a_command_outside_the_limits_and_a_tampered_row():
    from cpg.protocols.controller_checks import check_table

    ctl = hco_controller(warm_ticks=100)
    table = make_instance(ctl, "numba").run(80).table(ctl.joint_names)
    clean = check_table(ctl, table)
    assert clean.rows == 80 and clean.outside_limits == 0 and clean.max_deviation_deg == 0.0
    tampered = {k: v.copy() for k, v in table.items()}
    tampered["left_knee_deg"][5] = 181.5  # past a straight knee
    bad = check_table(ctl, tampered)
    assert bad.outside_limits == 1 and bad.max_deviation_deg == pytest.approx(181.5 - table["left_knee_deg"][5])


def test_precision_check_reports_float32_against_float64():
    from cpg.protocols.controller_checks import precision

    p = precision(hco_controller(warm_ticks=100), 4.0)
    assert p["reference_spikes"] > 0 and p["within_2"] >= p["within_1"] >= p["exact"] > 0.99
    assert 0 < p["max_angle_error_deg"] < 0.1 and p["rms_angle_error_deg"] <= p["max_angle_error_deg"]


def test_cpg_simulate_reads_the_network_of_a_controller_file(tmp_path):
    ctl = hco_controller(warm_ticks=10)
    save_controller(ctl, tmp_path / "c.yaml")
    net = load_network(tmp_path / "c.yaml")
    assert net == ctl.network and net.name == ctl.name
