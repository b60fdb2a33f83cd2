"""The recorder: MCAP round trip, schemas, determinism, .rrd contents, argument errors."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

from cpg.errors import UserError
from cpg.model.network import Connection, Network, Neuron
from cpg.sim.kernel import Watch, simulate, simulate_population
from cpg.record import Recorder, config_hash, read_mcap, record_simulation, run_metadata

RERUN = Path(sys.executable).with_name("rerun")

# table04's IFA half-centre: two neurons that alternate (about 0.5 Hz)
HCO_NEURON = dict(vthresh=0.4, a=10.0, b=20.0, ginc=0.015, d=-25.94, tau=1.63)
HCO = Network(
    neurons=(Neuron("left", **HCO_NEURON), Neuron("right", **HCO_NEURON)),
    connections=(Connection("left", "right", -2000.0), Connection("right", "left", -2000.0)),
    name="hco_table04",
)


@pytest.fixture
def pinned_time(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")


def awkward_floats(rng, shape):
    """Values whose decimal forms are long and span magnitudes: a lossy writer would show."""
    return rng.normal(size=shape) * 10.0 ** rng.integers(-9, 6, size=shape)


def write_everything(path_mcap, path_rrd, rng, *, source="sim"):
    """One recording using every log_* call; returns what was logged."""
    n_steps, names = 300, ["CPG1", "CPG2", "CPG3"]
    t = np.arange(n_steps) * 0.002
    logged = {
        "t": t,
        "spike_t": t[[3, 3, 50, 120, 299]],
        "spike_n": np.array([0, 2, 1, 0, 2]),
        "v": awkward_floats(rng, (n_steps, 3)),
        "g": np.abs(awkward_floats(rng, (n_steps, 3))),
        "joints": {"left_hip": rng.normal(size=n_steps) * 20, "left_knee": 180 - np.abs(rng.normal(size=n_steps) * 30)},
        "legs": {"left": rng.normal(size=(n_steps, 3, 2)), "right": rng.normal(size=(n_steps, 3, 2))},
        "filter": {"left_hip_raw": awkward_floats(rng, n_steps)},
        "names": names,
    }
    meta = run_metadata("test_stage", config={"b": [1, 2.5], "a": "x"}, seed=7, source=source, extra={"note": "round trip"})
    with Recorder(path_mcap, path_rrd, source=source, metadata=meta) as rec:
        rec.log_spikes(logged["spike_t"], logged["spike_n"], names)
        rec.log_traces(t[:100], logged["v"][:100], logged["g"][:100], names)
        rec.log_traces(t[100:], logged["v"][100:], logged["g"][100:], names)  # later batch, same topic
        rec.log_joint_angles(t, logged["joints"])
        rec.log_stick_figure(t, logged["legs"])
        rec.log_scalars(t, f"/{source}/filter", logged["filter"], units="deg")
    logged["meta"] = meta
    return logged


def test_mcap_round_trip_is_exact(tmp_path, pinned_time):
    logged = write_everything(tmp_path / "run.mcap", None, np.random.default_rng(1))
    rec = read_mcap(tmp_path / "run.mcap")
    assert rec.metadata == logged["meta"]
    assert rec.source == "sim"
    np.testing.assert_array_equal(rec.spikes.times, logged["spike_t"])
    np.testing.assert_array_equal(rec.spikes.neurons, logged["spike_n"])
    assert rec.spikes.names == logged["names"]
    assert rec.traces.names == logged["names"]
    # bit-exact: compare the raw bytes of the float64 arrays, not approximately
    assert rec.traces.t.tobytes() == logged["t"].tobytes()
    assert rec.traces.v.tobytes() == logged["v"].tobytes()
    assert rec.traces.g.tobytes() == logged["g"].tobytes()
    v1, g1 = rec.traces.neuron("CPG2")
    np.testing.assert_array_equal(v1, logged["v"][:, 1])
    assert rec.joints.units == "deg"
    assert rec.joints.values.keys() == logged["joints"].keys()
    for name, values in logged["joints"].items():
        assert rec.joints.values[name].tobytes() == values.tobytes()
    for leg, pts in logged["legs"].items():
        assert rec.legs[leg].tobytes() == pts.tobytes()
    filt = rec.scalars["/sim/filter"]
    assert filt.units == "deg" and filt.values["left_hip_raw"].tobytes() == logged["filter"]["left_hip_raw"].tobytes()
    # log_time is the run's start (SOURCE_DATE_EPOCH, 1700000000 s) plus the step time in integer ns
    expected_ns = 1_700_000_000 * 10**9 + np.array([round(k * 0.002 * 1e9) for k in range(300)])
    assert rec.start_ns == 1_700_000_000 * 10**9
    np.testing.assert_array_equal(rec.log_times["/sim/neurons/v"], expected_ns)
    np.testing.assert_array_equal(rec.log_times["/sim/spikes"], expected_ns[[3, 3, 50, 120, 299]])


def test_every_message_validates_against_its_channel_schema(tmp_path, pinned_time):
    write_everything(tmp_path / "run.mcap", None, np.random.default_rng(2))
    counts: dict[str, int] = {}
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        validators = {}
        for cid, channel in summary.channels.items():
            schema = summary.schemas[channel.schema_id]
            if channel.message_encoding == "protobuf":  # Foxglove's own schemas, read in test_record_foxglove
                assert schema.encoding == "protobuf" and schema.name in (
                    "foxglove.JointStates", "foxglove.FrameTransforms", "foxglove.SceneUpdate")
                continue
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            doc = json.loads(schema.data)
            jsonschema.Draft202012Validator.check_schema(doc)
            validators[cid] = jsonschema.Draft202012Validator(doc)
        for _, channel, message in reader.iter_messages():
            if channel.id not in validators:
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                continue
            data = json.loads(message.data)
            validators[channel.id].validate(data)
            # flat: every field but the spike label is a plain number, so Foxglove can plot it
            assert all(isinstance(v, (int, float)) for k, v in data.items() if k != "label")
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == {
        "/sim/spikes": 5, "/sim/neurons/v": 300, "/sim/neurons/g": 300,
        "/sim/joints": 300, "/sim/robot/legs": 300, "/sim/robot/scene": 300, "/sim/filter": 300,
        "/joints/commanded": 300, "/transforms": 300,
    }


def test_identical_runs_give_byte_identical_mcap(tmp_path, pinned_time):
    write_everything(tmp_path / "a.mcap", None, np.random.default_rng(3))
    write_everything(tmp_path / "b.mcap", None, np.random.default_rng(3))
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    assert read_mcap(tmp_path / "a.mcap").metadata["start_time"] == "2023-11-14T22:13:20.000+00:00"


@pytest.mark.parametrize("source", ["firmware", "physics", "hardware"])
def test_every_source_uses_the_same_topics_under_its_name(tmp_path, pinned_time, source):
    write_everything(tmp_path / "run.mcap", None, np.random.default_rng(4), source=source)
    rec = read_mcap(tmp_path / "run.mcap")
    assert rec.source == source and rec.metadata["source"] == source
    groups = ("spikes", "neurons/v", "neurons/g", "joints", "robot/legs", "robot/scene", "filter")
    role = "commanded" if source == "firmware" else "measured"  # a plan commands, a body is measured
    assert set(rec.log_times) == {f"/{source}/{group}" for group in groups} | {f"/joints/{role}", "/transforms"}


def test_record_simulation_round_trip(tmp_path, pinned_time):
    result = simulate(HCO, 4.0, traces=True)
    record_simulation(result, HCO, tmp_path / "hco.mcap", stage="half_centre")
    rec = read_mcap(tmp_path / "hco.mcap")
    steps, neurons = np.nonzero(result.raster[0])
    assert len(steps) > 10  # the half-centre oscillates
    np.testing.assert_array_equal(rec.spikes.times, steps * 0.002)
    np.testing.assert_array_equal(rec.spikes.neurons, neurons)
    assert rec.spikes.names == ["left", "right"]
    assert rec.traces.v.tobytes() == result.v[0].tobytes()
    assert rec.traces.g.tobytes() == result.g[0].tobytes()
    assert len(rec.traces.t) == 2001 and rec.traces.t[-1] == 2000 * 0.002
    assert rec.metadata["stage"] == "half_centre"
    assert rec.other_metadata["network"]["name"] == "hco_table04"
    assert float(rec.other_metadata["network"]["h"]) == 0.002


def test_record_simulation_writes_only_the_steps_a_member_ran(tmp_path, pinned_time):
    params, weights = HCO.params()[None], HCO.weights()[None]
    result = simulate_population(params, weights, 2001, traces=True, watch=Watch(sequence=(0, 1, 0)))
    ran = int(result.steps_run[0])
    assert ran < 2001
    record_simulation(result, HCO, tmp_path / "early.mcap")
    rec = read_mcap(tmp_path / "early.mcap")
    assert len(rec.traces.t) == ran
    assert rec.traces.v.tobytes() == result.v[0, :ran].tobytes()
    assert len(rec.spikes.times) == int(result.raster[0].sum())


def test_run_metadata_provenance(monkeypatch, pinned_time):
    config = {"stage1": {"population": 20, "rate": 0.5}, "seed": 3}
    canonical = '{"seed":3,"stage1":{"population":20,"rate":0.5}}'
    meta = run_metadata("stage1_frequency", config=config, seed=3)
    assert meta["config_sha256"] == hashlib.sha256(canonical.encode()).hexdigest()
    assert config_hash({"seed": 3, "stage1": {"rate": 0.5, "population": 20}}) == meta["config_sha256"]
    assert config_hash({**config, "seed": 4}) != meta["config_sha256"]
    assert meta["seed"] == "3" and meta["stage"] == "stage1_frequency" and meta["source"] == "sim"
    assert len(meta["git_commit"]) == 40 or meta["git_commit"] == "unknown"
    assert meta["version_numpy"] == np.__version__
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in meta.items())
    assert run_metadata("x")["config_sha256"] == "none"
    with pytest.raises(UserError, match="'seed'"):
        run_metadata("x", extra={"seed": "1"})
    with pytest.raises(UserError, match="config"):
        run_metadata("x", config={"a": float("nan")})
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "yesterday")
    with pytest.raises(UserError, match="SOURCE_DATE_EPOCH"):
        run_metadata("x")


def test_rrd_has_the_expected_entities_and_loads(tmp_path, pinned_time):
    from rerun.chunk import RrdReader

    logged = write_everything(tmp_path / "run.mcap", tmp_path / "run.rrd", np.random.default_rng(5))
    reader = RrdReader(str(tmp_path / "run.rrd"))
    assert len(reader.recordings()) == 1 and reader.recordings()[0].application_id == "cpg"
    assert len(reader.blueprints()) == 1
    rows: dict[str, int] = {}
    for chunk in reader.stream().to_chunks():
        if not chunk.is_static:
            assert chunk.timeline_names == ["sim_time"]
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    assert rows == {
        "/sim/spikes": 4,  # one raster row per step with spikes (two neurons fired at step 3)
        "/sim/neurons/v": 300, "/sim/neurons/g": 300,
        "/sim/joints/commanded/left_hip": 300, "/sim/joints/commanded/left_knee": 300,  # one entity per joint
        "/sim/robot/left": 300, "/sim/robot/right": 300, "/sim/filter": 300,
    }
    properties = [c for c in reader.stream().to_chunks() if c.entity_path == "/__properties/run"]
    assert properties, "run metadata must be a recording property"
    batch = properties[0].to_record_batch().to_pylist()[0]
    assert any(logged["meta"]["config_sha256"] in str(v) for v in batch.values())
    origins = set()
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        for row in chunk.to_record_batch().to_pydict().get("ViewBlueprint:space_origin", []):
            origins.update(row or [])
    # the joint views start at the root: each overlays its joint from every source and role
    assert origins == {"/sim/spikes", "/sim/neurons/v", "/sim/neurons/g", "/", "/sim/filter", "/sim/robot"}
    verify = subprocess.run([str(RERUN), "rrd", "verify", str(tmp_path / "run.rrd")], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_rrd_raster_marks_each_spiking_neuron_at_its_index(tmp_path):
    from rerun.chunk import RrdReader

    with Recorder(rrd_path=tmp_path / "s.rrd", metadata=run_metadata("t")) as rec:
        rec.log_spikes([0.0, 0.0, 0.5], [0, 2, 1], ["a", "b", "c"])
    chunk = next(c for c in RrdReader(str(tmp_path / "s.rrd")).stream().to_chunks()
                 if c.entity_path == "/sim/spikes" and not c.is_static)
    table = chunk.to_record_batch().to_pydict()
    values = [[None if x != x else x for x in row] for row in table["Scalars:scalars"]]
    assert values == [[0.0, None, 2.0], [None, 1.0, None]]


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.log_spikes([0.0, 0.1], [0], ["a"]), "2 spike times"),
        (lambda r: r.log_spikes([0.0], [3], ["a", "b"]), "0..1"),
        (lambda r: r.log_spikes([float("nan")], [0], ["a"]), "index 0"),
        (lambda r: r.log_traces([0.0, 0.2, 0.1], np.zeros((3, 1)), np.zeros((3, 1)), ["a"]), "backwards at index 2"),
        (lambda r: r.log_traces([0.0, 0.1], np.zeros((3, 1)), np.zeros((3, 1)), ["a"]), "expected shape"),
        (lambda r: r.log_traces([0.0], [[np.inf]], [[0.0]], ["a"]), "not finite"),
        (lambda r: r.log_traces([-1.0], [[0.0]], [[0.0]], ["a"]), ">= 0"),
        (lambda r: r.log_traces([0.0], [[0.0, 1.0]], [[0.0, 1.0]], ["t", "a"]), "'t' is the time field"),
        (lambda r: r.log_joint_angles([0.0, 0.1], {"left_hip": [1.0]}), "'left_hip'"),
        (lambda r: r.log_stick_figure([0.0], {"middle": np.zeros((1, 3, 2))}), "unknown leg"),
        (lambda r: r.log_stick_figure([0.0], {"left": np.zeros((1, 2, 2))}), "expected shape"),
        (lambda r: r.log_scalars([0.0], "/sim/joints", {"x": [1.0]}), "pick another topic"),
        (lambda r: r.log_scalars([0.0], "/hardware/filter", {"x": [1.0]}), "/sim/"),
    ],
)
def test_bad_arguments_give_one_clear_error(tmp_path, call, message):
    with Recorder(tmp_path / "bad.mcap", metadata=run_metadata("t")) as rec:
        with pytest.raises(UserError, match=message):
            call(rec)


def test_recorder_misuse_is_refused(tmp_path):
    with pytest.raises(UserError, match="mcap_path"):
        Recorder()
    with pytest.raises(UserError, match="source"):
        Recorder(tmp_path / "x.mcap", source="hardware", metadata=run_metadata("t"))  # metadata says sim
    with Recorder(tmp_path / "y.mcap", metadata=run_metadata("t")) as rec:
        rec.log_joint_angles([0.0], {"left_hip": [1.0]})
        with pytest.raises(UserError, match="differ"):
            rec.log_joint_angles([0.1], {"right_hip": [1.0]})
    with pytest.raises(UserError, match="closed"):
        rec.log_joint_angles([0.2], {"left_hip": [1.0]})


def test_reader_names_the_file_it_cannot_read(tmp_path):
    with pytest.raises(UserError, match="missing.mcap"):
        read_mcap(tmp_path / "missing.mcap")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(UserError, match="junk.mcap"):
        read_mcap(tmp_path / "junk.mcap")
