"""Bad input fails with one line naming the file/field (UserError / NetworkError), never a
traceback or a silently wrong number; plus the reviewer's smaller fixes (formatting, docs,
dead code, one config hash)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cpg.io.config
import cpg.sim.kernel
import cpg.record
from cpg.model.readout import joint_mapping_from_dict
from cpg.readout.angles import run_angles
from cpg.cli import main
from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.gait import ingest_gait, source_columns
from cpg.protocols.half_centre import hco_cycles, stepped_input_run, table04_networks, table11_neurons
from cpg.io.tables import read_table
from cpg.model.network import Connection, Network, NetworkError, Neuron, load_network, network_from_dict, save_network
from cpg.sim.kernel import steps_for
from cpg.record import Recorder
from cpg.reporting import fmt, html_table
from cpg.robot import load_geometry
from cpg.analysis.coupling import coupling_ranges
from cpg.model.topologies import read_thesis_tables, thesis_1p5hz
from cpg.protocols.canonical import canonical_application

DATA = Path(__file__).resolve().parents[1] / "data" / "thesis"
T08, T09 = DATA / "table08_canonical_1p5hz.csv", DATA / "table09_network2_1p5hz.csv"
NEURON = {"vthresh": 0.4, "a": 10, "b": 20, "ginc": 0.015, "d": -25.94, "tau": 1.63}


def hco(**meta) -> Network:
    neurons = tuple(Neuron(n, **NEURON) for n in ("CPG1", "CPG2"))
    links = (Connection("CPG1", "CPG2", -2000.0), Connection("CPG2", "CPG1", -2000.0))
    return Network(neurons, links, name="hco", meta=meta)


MAPPING = joint_mapping_from_dict({"joints": [
    {"name": "hip", "terms": {"CPG1": 1, "CPG2": -1}, "range_deg": [-10, 35], "filter": {"fc1": 15, "fc2": 2}}]})


@pytest.fixture
def net_file(tmp_path) -> Path:
    path = tmp_path / "net.yaml"
    save_network(hco(joints=MAPPING.to_dict()["joints"]), path)
    return path


def one_line_error(capsys, argv, *fragments, code: int = 1) -> str:
    """One line on stderr, no traceback; exit 1 for a runtime error (bad file), 2 for bad usage."""
    assert main(argv) == code
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for f in fragments:
        assert f in err, (f, err)
    return err


# --- 1, 2: network files ------------------------------------------------------------------

def test_required_neuron_field_set_to_null_is_missing(tmp_path):
    raw = {"neurons": [{"name": "A", **NEURON, "a": None}]}
    with pytest.raises(NetworkError, match=r"neuron 'A': missing field 'a'"):
        network_from_dict(raw, "net.yaml")
    path = tmp_path / "net.yaml"
    path.write_text("neurons:\n  - {name: A, vthresh: 0.4, a: null, b: 20, ginc: 0.015, d: -25.94, tau: 1.63}\n")
    with pytest.raises(NetworkError, match=r"net\.yaml: neuron 'A': missing field 'a'"):
        load_network(path)


@pytest.mark.parametrize("meta", [[1, 2], "abc", 3])
def test_meta_must_be_a_mapping(meta):
    with pytest.raises(NetworkError, match=r"net\.yaml: 'meta' must be a mapping"):
        network_from_dict({"neurons": [{"name": "A", **NEURON}], "meta": meta}, "net.yaml")


def test_meta_null_is_empty():
    assert network_from_dict({"neurons": [{"name": "A", **NEURON}], "meta": None}).meta == {}


# --- 3, 4, 5: cpg angles --------------------------------------------------------------------

def test_servo_samples_of_a_run_shorter_than_one_tick():
    run = run_angles(hco(), MAPPING, 0.01)
    with pytest.raises(UserError, match=r"duration 0\.01 s is shorter than one servo tick"):
        run.servo_samples(0.0, 0.01, 0.02)
    with pytest.raises(UserError, match=r"start must be a finite number >= 0"):
        run.servo_samples(-0.1, 0.01, 0.02)


def test_cli_duration_shorter_than_one_tick(capsys, net_file, tmp_path):
    one_line_error(capsys, ["angles", str(net_file), "--duration", "0.01", "--out", str(tmp_path / "o")],
                   "--duration 0.01 s is shorter than one servo tick")


@pytest.mark.parametrize("scale_from", [math.nan, -0.5, 0.2, 1.0, math.inf])
def test_run_angles_scale_from_must_lie_in_the_run(scale_from):
    with pytest.raises(UserError, match=r"scale_from_s must be a finite number with 0 <= scale_from_s < duration_s"):
        run_angles(hco(), MAPPING, 0.2, scale_from_s=scale_from)


@pytest.mark.parametrize("duration", [math.nan, math.inf, 0.0, -1.0])
def test_run_angles_duration_must_be_finite_and_positive(duration):
    with pytest.raises(UserError, match=r"duration_s must be a finite number > 0 s"):
        run_angles(hco(), MAPPING, duration)


@pytest.mark.parametrize("args, fragment", [
    (["--duration", "inf"], "argument --duration: must be a finite number > 0 s, got 'inf'"),
    (["--duration", "nan"], "argument --duration: must be a finite number > 0 s, got 'nan'"),
    (["--duration", "0.5", "--scale-from", "nan"], "argument --scale-from: must be a finite number >= 0 s, got 'nan'"),
    (["--duration", "0.5", "--scale-from", "-1"], "got '-1'"),
])
def test_cli_duration_and_scale_from_are_usage_errors(capsys, net_file, tmp_path, args, fragment):
    one_line_error(capsys, ["angles", str(net_file), *args, "--out", str(tmp_path / "o"), "--no-record"], fragment,
                   code=2)
    assert not (tmp_path / "o").exists()


def test_simulate_inf_duration_message_says_finite():
    with pytest.raises(NetworkError, match="duration must be a finite number > 0 s, got inf"):
        cpg.sim.kernel.simulate(hco(), math.inf)


def test_cli_unwritable_out_and_recordings(capsys, net_file, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    # output places are checked before any work: usage errors (exit 2), nothing created
    one_line_error(capsys, ["angles", str(net_file), "--duration", "0.1", "--out", str(blocker / "o"), "--no-record"],
                   f"--out {blocker / 'o'}: {blocker} is not a directory", code=2)
    one_line_error(capsys, ["simulate", str(net_file), "--duration", "0.1", "--out", str(tmp_path / "a" / "b")],
                   f"--out {tmp_path / 'a' / 'b'}: directory {tmp_path / 'a'} does not exist", code=2)
    assert not (tmp_path / "a").exists()
    for flag in ("--mcap", "--rrd"):
        target = tmp_path / "nonexistent_dir" / f"x.{flag[2:]}"
        one_line_error(capsys, ["simulate", str(net_file), "--duration", "0.1", "--out", str(tmp_path / "s"),
                                flag, str(target)], f"{flag} {target}: directory {target.parent} does not exist",
                       code=2)
        assert not target.parent.exists() and not (tmp_path / "s").exists()
    # a directory where the CSV should go: found when writing (exit 1), no temporary file left
    (tmp_path / "o" / "angles.csv").mkdir(parents=True)
    one_line_error(capsys, ["angles", str(net_file), "--duration", "0.1", "--out", str(tmp_path / "o"), "--no-record"],
                   f"{tmp_path / 'o' / 'angles.csv'}: cannot write")
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["angles.csv"]


def test_recorder_unwritable_paths(tmp_path):
    with pytest.raises(UserError, match=r"cannot write MCAP recording \(Is a directory\)"):
        Recorder(mcap_path=tmp_path, metadata={"stage": "t"})
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(UserError, match=r"x\.rrd: cannot write \.rrd recording"):
        Recorder(rrd_path=blocker / "x.rrd", metadata={"stage": "t"})


# --- 6: gait time series --------------------------------------------------------------------

def test_gait_series_with_only_a_header(tmp_path):
    series = tmp_path / "walk.csv"
    series.write_text(",".join(source_columns("hip_flexion")) + "\n")
    events = tmp_path / "events.csv"
    events.write_text("time_s,leg,event\n0.1,left,foot_strike\n1.1,left,foot_strike\n")
    with pytest.raises(UserError, match=r"walk\.csv: column 'time_s' has 0 data row\(s\); a stride needs at least 4"):
        ingest_gait(series, events)


# --- 7, 8: thesis tables --------------------------------------------------------------------

def test_read_table_of_an_empty_file(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(UserError, match=r"empty\.csv: file is empty"):
        read_table(tmp_path / "empty.csv", ["a"])


@pytest.mark.parametrize("table, column, reader", [
    ("table04_ifa2_test.csv", "model", table04_networks),
    ("table11_single_neuron_demo.csv", "demo", table11_neurons),
])
def test_half_centre_tables_need_their_label_column(tmp_path, table, column, reader):
    path = tmp_path / table
    pd.read_csv(DATA / table).drop(columns=[column]).to_csv(path, index=False)
    with pytest.raises(UserError, match=rf"{table}: missing column '{column}'"):
        reader(path)


def test_geometry_file_errors(tmp_path):
    with pytest.raises(UserError, match=r"nope\.csv: cannot read"):
        load_geometry(tmp_path / "nope.csv")
    geo = pd.read_csv(DATA / "redbot_geometry.csv")
    geo.drop(columns=["symbol"]).to_csv(tmp_path / "g1.csv", index=False)
    with pytest.raises(UserError, match=r"g1\.csv: missing column 'symbol'"):
        load_geometry(tmp_path / "g1.csv")
    bad = geo.copy()
    bad.loc[bad["symbol"] == "l2", "value"] = "x"
    bad.to_csv(tmp_path / "g2.csv", index=False)
    with pytest.raises(UserError, match=r"g2\.csv: row 3 \(symbol l2\), column 'value': 'x' is not a finite number"):
        load_geometry(tmp_path / "g2.csv")
    bad = geo.copy()
    bad.loc[bad["symbol"] == "m2", "unit"] = "lb"
    bad.to_csv(tmp_path / "g3.csv", index=False)
    with pytest.raises(UserError, match=r"g3\.csv: row \d+ \(symbol m2\), column 'unit': 'lb' is not one of g, kg"):
        load_geometry(tmp_path / "g3.csv")


def test_thesis_network_table_errors(tmp_path):
    with pytest.raises(UserError, match=r"nope\.csv: cannot read"):
        read_thesis_tables(tmp_path / "nope.csv", T09)
    t8 = pd.read_csv(T08)
    t8.drop(columns=["group"]).to_csv(tmp_path / "a.csv", index=False)
    with pytest.raises(UserError, match=r"a\.csv: missing column 'group'"):
        read_thesis_tables(tmp_path / "a.csv", T09)
    t8.drop(columns=["I270"]).to_csv(tmp_path / "b.csv", index=False)
    with pytest.raises(UserError, match=r"b\.csv: missing column 'I270'"):
        read_thesis_tables(tmp_path / "b.csv", T09)
    blank = t8.copy()
    blank.loc[1, "I180"] = np.nan
    blank.to_csv(tmp_path / "c.csv", index=False)
    with pytest.raises(UserError, match=r"c\.csv: row 3 \(motor\), column 'I180': empty"):
        read_thesis_tables(tmp_path / "c.csv", T09)


# --- 9: stepped input -----------------------------------------------------------------------

def test_stepped_input_refuses_ifa2():
    neuron = Neuron("n", **{**NEURON, "a": 0.0}, t_reset=0.2)
    with pytest.raises(UserError, match=r"neuron n: stepped-input demo takes a plain IFA neuron.*t_reset = 0\.2"):
        stepped_input_run(neuron, 10.0, t_on=0.1, t_off=0.2, duration=0.3)


# --- 10, 11: topologies ---------------------------------------------------------------------

def stage_rows():
    s1 = pd.read_csv(DATA / "table12_stage1_frequency.csv")
    s2 = pd.read_csv(DATA / "table13_stage2_phase.csv")
    return s1[np.isclose(s1["frequency_hz"], 1.5)].iloc[0].to_dict(), \
        s2[np.isclose(s2["frequency_hz"], 1.5) & np.isclose(s2["phase_deg"], 90)].iloc[0].to_dict()


def knee_weight(top) -> float:
    return next(c.weight for c in top.network.connections if c.target == "LKE")


def test_i23_scale_zero_is_kept_and_nan_is_refused():
    row1, row2 = stage_rows()
    flt = FilterParams(15.0, 5.0, 160.0, 0.0)
    row2.pop("I23_scale", None)
    plain = knee_weight(canonical_application(row1, row2, 1.5, flt, flt))
    assert plain == pytest.approx(row2["I23"])
    assert knee_weight(canonical_application(row1, {**row2, "I23_scale": None}, 1.5, flt, flt)) == plain
    assert knee_weight(canonical_application(row1, {**row2, "I23_scale": 2.0}, 1.5, flt, flt)) == 2 * plain
    assert knee_weight(canonical_application(row1, {**row2, "I23_scale": 0.0}, 1.5, flt, flt)) == 0.0
    for bad in (math.nan, math.inf):
        with pytest.raises(UserError, match=r"1\.5 Hz: stage-2 row's I23_scale must be finite"):
            canonical_application(row1, {**row2, "I23_scale": bad}, 1.5, flt, flt)
    with pytest.raises(UserError, match=r"I23_scale must be a number, got 'x'"):
        canonical_application(row1, {**row2, "I23_scale": "x"}, 1.5, flt, flt)


def test_coupling_ranges_without_connections():
    lonely = Network((Neuron("A", **NEURON),), name="lonely")
    with pytest.raises(UserError, match=r"lonely: coupling ranges need at least one non-zero connection weight"):
        coupling_ranges(lonely)


# --- 12: report tables ----------------------------------------------------------------------

def test_html_table_keeps_int_columns_ints():
    df = pd.DataFrame({"count": [12345, 2], "ratio": [0.5, 1.25], "label": ["yes", "no"]})
    out = html_table(df)
    assert '<td class="num">12345</td>' in out and "1.234e+04" not in out  # numbers are right-aligned cells
    assert '<td class="num">0.5</td>' in out and '<td class="num">1.25</td>' in out
    assert '<td class="ok">yes</td>' in out
    assert html_table(pd.DataFrame({"n": [123456789], "x": [0.1]})).count('<td class="num">123456789</td>') == 1
    assert fmt(np.int64(98765)) == "98765" and fmt(12345.0) == "1.234e+04" and fmt(True) == "True"


# --- 13: joint mapping errors ---------------------------------------------------------------

def test_filter_error_names_the_joint_once():
    raw = {"joints": [{"name": "a", "terms": {"A": 1}, "range_deg": [0, 1], "filter": {"fc1": "x", "fc2": 1}}]}
    with pytest.raises(UserError) as exc:
        joint_mapping_from_dict(raw)
    assert str(exc.value) == "joint mapping: joint 'a': filter fc1 must be a finite number, got 'x'"
    raw["joints"][0]["filter"] = {"fc1": -1, "fc2": 1}
    with pytest.raises(UserError) as exc:
        joint_mapping_from_dict(raw)
    assert str(exc.value).count("joint 'a'") == 1 and "cut-off frequencies must be > 0 Hz" in str(exc.value)


# --- one hash, step counting, the 1.5 Hz networks, steady state -----------------------------

def test_one_config_hash_for_pipeline_and_recordings():
    """The hash has one home, cpg.record; the config reader below it does not re-export it."""
    assert not hasattr(cpg.io.config, "config_hash")
    config = {"note": "Schrittfrequenz µ", "seed": 1}
    assert cpg.record.run_metadata("t", config=config)["config_sha256"] == cpg.record.config_hash(config)


def test_steps_for_absorbs_rounding_just_below_a_whole_step():
    assert 0.086 / 0.002 < 43 and steps_for(0.086, 0.002) == 44


def test_thesis_1p5hz_returns_six_networks():
    assert len(thesis_1p5hz(*read_thesis_tables(T08, T09))) == 6


def test_steady_from_is_nan_only_without_a_complete_cycle():
    raster = np.zeros((100, 2), dtype=np.uint8)
    raster[[10, 30], 0] = 1
    raster[20, 1] = 1
    one_onset = raster.copy()
    one_onset[30, 0] = 0
    assert math.isnan(hco_cycles(one_onset, 0.002).steady_from_s)
    one_cycle = hco_cycles(raster, 0.002)
    assert len(one_cycle.frequency_hz) == 1 and one_cycle.steady_from_s == pytest.approx(0.02)


# --- issue 15: physical and numerical sanity before any work ---------------------------------

def mapping_with(**joint) -> dict:
    base = {"name": "hip", "terms": {"CPG1": 1, "CPG2": -1}, "range_deg": [-10, 35], "filter": {"fc1": 15, "fc2": 2}}
    base.update(joint)
    return {"joints": [base]}


@pytest.mark.parametrize("joint, fragment", [
    ({"name": None}, "joint 0: 'name' must be a non-empty string, got None"),
    ({"name": ""}, "joint 0: 'name' must be a non-empty string, got ''"),
    ({"terms": {None: 1}}, "joint 'hip': terms: neuron names must be non-empty strings, got None"),
    ({"terms": {"CPG1": 0, "CPG2": 0.0}}, "joint 'hip': every gain in 'terms' is 0: the joint would never move"),
    ({"filter": {"fc1": 15, "fc2": 2, "B": -1e6}}, "joint 'hip': filter B must be >= 0 1/s"),
    ({"filter": {"fc1": 15, "fc2": 2, "A": 1e7}}, "joint 'hip': filter A = 10000000.0 1/s is above 10000 1/s"),
])
def test_joint_mappings_that_cannot_move_a_joint(joint, fragment):
    with pytest.raises(UserError) as err:
        joint_mapping_from_dict(mapping_with(**joint), "j.yaml")
    assert str(err.value) == f"j.yaml: {fragment}" or str(err.value).startswith(f"j.yaml: {fragment}")


@pytest.mark.parametrize("key", ["fc1", "fc2"])
def test_filter_cut_off_must_be_below_the_steps_nyquist_frequency(key):
    filt = {"fc1": 15, "fc2": 2, key: 1e12}
    mapping = joint_mapping_from_dict(mapping_with(filter=filt))
    with pytest.raises(UserError, match=rf"joint 'hip': filter {key} = 1000000000000.0 Hz is not below the Nyquist "
                                        r"frequency 250 Hz of network 'hco'"):
        mapping.check_against(hco())
    with pytest.raises(UserError, match="Nyquist"):
        run_angles(hco(), mapping, 0.2)
    filt[key] = 249.0  # just below: accepted
    joint_mapping_from_dict(mapping_with(filter=filt)).check_against(hco())


@pytest.mark.parametrize("change, fragment", [
    ({"b": 1400.0}, "h*(b + ginc) = 2.8 is not below RK4's stability limit 2.785"),
    ({"b": 20.0, "ginc": 1400.0}, "h*(b + ginc) = 2.84 is not below RK4's stability limit 2.785"),
    ({"tau": 0.0005}, "h/tau = 4 is not below RK4's stability limit 2.785"),
])
def test_rk4_stability_limit_is_checked_per_neuron(change, fragment):
    with pytest.raises(NetworkError, match=re.escape(fragment)):
        Network((Neuron("A", **{**NEURON, **change}),), name="n")


def test_rk4_limit_oracle_the_growth_factor():
    """The limit is where RK4's amplification |1 + z + z^2/2 + z^3/6 + z^4/24| reaches 1 on z = -h(b+g)."""
    from cpg.model.network import RK4_LIMIT

    def growth(z):
        return abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)

    assert growth(-RK4_LIMIT) < 1 < growth(-RK4_LIMIT - 0.001)
    Network((Neuron("A", **{**NEURON, "b": 1390.0, "ginc": 0.0}),), name="n")  # h b = 2.78: accepted


def test_excitatory_flag_must_be_a_boolean():
    raw = {"neurons": [{"name": "A", **NEURON}, {"name": "B", **NEURON}],
           "connections": [{"source": "A", "target": "B", "weight": 3}], "excitatory": "yes please"}
    with pytest.raises(NetworkError, match=r"'excitatory' must be true or false, got 'yes please'"):
        network_from_dict(raw, "net.yaml")
    raw["excitatory"] = True
    net = network_from_dict(raw, "net.yaml")
    assert network_from_dict(net.to_dict(), "again").weights()[0, 1] == 3


def test_gait_gap_is_refused_at_ingest(tmp_path):
    cols = source_columns("hip_flexion")
    t = np.arange(0, 3, 1 / 60)
    t[100:] += 1000.0
    lines = [",".join(cols)] + [",".join([repr(float(x))] + ["1.0"] * (len(cols) - 1)) for x in t]
    series = tmp_path / "walk.csv"
    series.write_text("\n".join(lines) + "\n")
    events = tmp_path / "events.csv"
    events.write_text("time_s,leg,event\n0.1,left,foot_strike\n1.1,left,foot_strike\n")
    with pytest.raises(UserError, match=r"walk\.csv: rows 101-102, column 'time_s': a step of 1000\.02 s"):
        ingest_gait(series, events)
