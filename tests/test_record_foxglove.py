"""Standard recordings: foxglove.JointStates and foxglove.FrameTransforms read by the readers Foxglove
and rerun use (the `mcap` reader, rerun's MCAP importer), one schema name per message body, the
robot run's wall-clock start, and the plan and robot run as one rerun recording."""

from __future__ import annotations

import json
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rerun.chunk import McapReader, RrdReader

from cpg.errors import UserError
from cpg.record import Recorder, read_mcap, run_metadata
from cpg.robot import Geometry, pose

RERUN = Path(sys.executable).with_name("rerun")
EPOCH_S = 1_700_000_000
JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")


@pytest.fixture
def pinned_time(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", str(EPOCH_S))


def gait(n: int = 60) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A walking-like pattern in RedBot degrees: hips swing in antiphase, knees bend in swing."""
    t = np.arange(n) * 0.02
    phase = 2 * np.pi * t
    return t, {"left_hip": 20 * np.sin(phase), "left_knee": 165 + 10 * np.cos(phase),
               "right_hip": -20 * np.sin(phase), "right_knee": 165 - 10 * np.cos(phase)}


def rerun_messages(path, topic: str) -> list[dict]:
    """The rows rerun's own MCAP importer decodes for one topic (its 'foxglove' and 'protobuf' decoders)."""
    rows = []
    for chunk in McapReader(str(path)).stream().to_chunks():
        if chunk.entity_path == topic and "message_log_time" in chunk.timeline_names:
            rows += chunk.to_record_batch().to_pylist()
    return sorted(rows, key=lambda r: r["message_log_time"])


def schemas_by_topic(path) -> dict[str, tuple[str, str, str]]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding, c.message_encoding)
            for c in summary.channels.values()}


def test_joint_states_are_foxglove_schemas_in_radians_equal_to_the_degrees(tmp_path, pinned_time):
    t, angles = gait()
    torques = {j: np.linspace(-0.1, 0.1, len(t)) * (k + 1) for k, j in enumerate(JOINTS)}
    with Recorder(tmp_path / "p.mcap", None, source="physics", metadata=run_metadata("t", source="physics")) as rec:
        rec.log_joint_angles(t, angles, effort_nm=torques)
        rec.log_joint_states(t, "commanded", {j: a + 1.0 for j, a in angles.items()})
    topics = schemas_by_topic(tmp_path / "p.mcap")
    assert topics["/joints/measured"] == ("foxglove.JointStates", "protobuf", "protobuf")
    assert topics["/joints/commanded"] == ("foxglove.JointStates", "protobuf", "protobuf")
    assert topics["/transforms"] == ("foxglove.FrameTransforms", "protobuf", "protobuf")
    old = read_mcap(tmp_path / "p.mcap").joints  # the human-readable channel, degrees
    for topic, offset in (("/joints/measured", 0.0), ("/joints/commanded", 1.0)):
        rows = rerun_messages(tmp_path / "p.mcap", topic)
        assert len(rows) == len(t)
        for k, row in enumerate(rows):
            (message,) = row["foxglove.JointStates:message"]
            ns = EPOCH_S * 10**9 + round(t[k] * 1e9)
            assert (message["timestamp"]["seconds"], message["timestamp"]["nanos"]) == divmod(ns, 10**9)
            assert [j["name"] for j in message["joints"]] == list(JOINTS)
            for joint in message["joints"]:
                expected = (old.values[joint["name"]][k] + offset) / 180 * np.pi
                assert joint["position"] == pytest.approx(expected, rel=1e-15, abs=1e-15)
                assert joint["velocity"] is None  # not given: left unset, not 0
                if topic == "/joints/measured":
                    assert joint["effort"] == torques[joint["name"]][k]
                else:
                    assert joint["effort"] is None


def _rotate_y(q_xyzw, v):
    """v rotated by a unit quaternion (x, y, z, w), written out as q v q*."""
    x, y, z, w = q_xyzw
    u = np.array([x, y, z])
    return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))


def test_frame_transforms_chain_to_the_feet_of_the_kinematics(tmp_path, pinned_time):
    t, angles = gait(25)
    with Recorder(tmp_path / "s.mcap", None, source="sim", metadata=run_metadata("t")) as rec:
        rec.log_joint_angles(t, angles)
    # rerun reads them as Transform3D, one row per transform of a message
    by_time: dict = {}
    for row in rerun_messages(tmp_path / "s.mcap", "/transforms"):
        for parent, child, tr, q in zip(row["Transform3D:parent_frame"], row["Transform3D:child_frame"],
                                        row["Transform3D:translation"], row["Transform3D:quaternion"]):
            by_time.setdefault(row["message_log_time"], {})[child] = (parent, np.array(tr), np.array(q))
    assert len(by_time) == len(t)
    expected = pose(*(angles[j] for j in JOINTS), Geometry())
    for k, (_, links) in enumerate(sorted(by_time.items())):
        assert len(links) == 8  # sagittal, hip, and thigh, shin, foot per leg
        assert links["hip"][0] == "world" and links["sagittal"][0] == "world"
        for leg, lp in (("left", expected.left), ("right", expected.right)):
            # walk foot -> world: each frame's point expressed in its parent
            chain = [f"{leg}_foot", f"{leg}_shin", f"{leg}_thigh", "hip"]
            point = np.zeros(3)
            for child in chain:
                parent, tr, q = links[child]
                point = _rotate_y(q, point) + tr
            assert parent == "world"
            # the stick figure's (x, y) is drawn at (x, 0, y); rerun stores translations as float32
            np.testing.assert_allclose(point, [lp.foot[k, 0], 0.0, lp.foot[k, 1]], atol=1e-6)
            knee = _rotate_y(links[f"{leg}_thigh"][2], links[f"{leg}_shin"][1]) + links["hip"][1]
            np.testing.assert_allclose(knee, [lp.knee[k, 0], 0.0, lp.knee[k, 1]], atol=1e-6)


def test_each_message_body_has_its_own_schema_name(tmp_path, pinned_time):
    t, angles = gait(10)
    with Recorder(tmp_path / "h.mcap", None, source="hardware", metadata=run_metadata("t", source="hardware")) as rec:
        rec.log_joint_angles(t, angles)
        rec.log_joint_states(t, "commanded", angles)
        rec.log_scalars(t, "adc", {j: np.ones(len(t)) for j in JOINTS}, units="counts")
        rec.log_scalars(t, "pulse", {j: np.ones(len(t)) for j in JOINTS}, units="us")
        rec.log_scalars(t, "link", {"state": np.ones(len(t))}, units="code")
        rec.log_scalars(t, "sensors/feet", {"left": np.ones(len(t))}, units="0/1")
    with open(tmp_path / "h.mcap", "rb") as f:
        schemas = list(make_reader(f).get_summary().schemas.values())
    bodies: dict[str, set[bytes]] = {}
    for s in schemas:
        bodies.setdefault(s.name, set()).add(s.data)
    assert all(len(b) == 1 for b in bodies.values()), {n: len(b) for n, b in bodies.items()}
    assert {"cpg.scalars.adc", "cpg.scalars.pulse", "cpg.scalars.link", "cpg.scalars.sensors.feet",
            "cpg.JointAngles", "foxglove.JointStates", "foxglove.FrameTransforms"} == set(bodies)
    # the two JointStates topics share the one registered schema
    assert sum(s.name == "foxglove.JointStates" for s in schemas) == 1
    topics = schemas_by_topic(tmp_path / "h.mcap")
    assert topics["/hardware/adc"][0] == "cpg.scalars.adc" and topics["/hardware/joints"][0] == "cpg.JointAngles"


def test_simulation_recordings_with_joint_states_stay_byte_identical(tmp_path, pinned_time):
    t, angles = gait()
    for name in ("a", "b"):
        with Recorder(tmp_path / f"{name}.mcap", None, source="sim", metadata=run_metadata("t")) as rec:
            rec.log_joint_angles(t, angles)
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    assert read_mcap(tmp_path / "a.mcap").start_ns == EPOCH_S * 10**9


def test_a_robot_run_keeps_its_wall_clock_start_whatever_source_date_epoch_says(pinned_time):
    before = datetime.now(timezone.utc)
    hardware = datetime.fromisoformat(run_metadata("t", source="hardware")["start_time"])
    assert before.replace(microsecond=before.microsecond // 1000 * 1000) <= hardware <= datetime.now(timezone.utc)
    assert run_metadata("t", source="physics")["start_time"] == "2023-11-14T22:13:20.000+00:00"  # simulations: pinned
    when = datetime(2026, 5, 4, 3, 2, 1, 500000, tzinfo=timezone.utc)
    assert run_metadata("t", source="hardware", start=when)["start_time"] == "2026-05-04T03:02:01.500+00:00"
    with pytest.raises(UserError, match="timezone-aware"):
        run_metadata("t", source="hardware", start=datetime(2026, 5, 4))


def test_joint_state_arguments_are_checked(tmp_path):
    t, angles = gait(5)
    with Recorder(tmp_path / "x.mcap", None, source="hardware", metadata=run_metadata("t", source="hardware")) as rec:
        with pytest.raises(UserError, match="role must be one of commanded, measured"):
            rec.log_joint_states(t, "planned", angles)
        with pytest.raises(UserError, match="effort_nm must name the joints"):
            rec.log_joint_angles(t, angles, effort_nm={"left_hip": np.zeros(5)})
        with pytest.raises(UserError, match="not finite"):
            rec.log_joint_states(t, "commanded", {**angles, "left_hip": np.full(5, np.nan)})


def test_plan_and_robot_run_are_one_rerun_recording_with_joint_overlays(tmp_path):
    """A constructed journal finalised as `cpg hw finalise` does: plan.rrd and run.rrd share app and
    recording id, their entities do not collide, and each joint's view names plan and robot."""
    from test_hardware_accounting import _journalled_run, sample

    (tmp_path / "run.json").write_text(json.dumps({"mode": "table", "plan_sha256": "abc",
                                                   "start_time": "2026-05-04T03:02:01.500+00:00"}))
    _journalled_run(tmp_path, [sample(k) for k in range(1, 30)])
    plan, run = RrdReader(str(tmp_path / "plan.rrd")), RrdReader(str(tmp_path / "run.rrd"))
    (p,), (r,) = plan.recordings(), run.recordings()
    assert (p.application_id, p.recording_id) == (r.application_id, r.recording_id)
    entities = {name: {c.entity_path for c in reader.stream().to_chunks() if not c.entity_path.startswith("/__")}
                for name, reader in (("plan", plan), ("run", run))}
    assert not entities["plan"] & entities["run"]
    assert {"/sim/joints/commanded/left_hip", "/hardware/joints/measured/left_hip",
            "/hardware/joints/commanded/left_hip"} <= entities["plan"] | entities["run"]
    for reader in (plan, run):
        queries = [row for c in reader.stream(store=reader.blueprints()[0]).to_chunks()
                   for row in c.to_record_batch().to_pydict().get("ViewContents:query", [])]
        hip = next(q for q in queries if any(e.endswith("/left_hip") for e in q))
        assert {"/sim/joints/commanded/left_hip", "/hardware/joints/measured/left_hip"} <= set(hip)
    # rerun itself merges the two files into one recording holding plan and robot
    merged = subprocess.run([str(RERUN), "rrd", "merge", str(tmp_path / "plan.rrd"), str(tmp_path / "run.rrd"),
                             "-o", str(tmp_path / "both.rrd")], capture_output=True, text=True)
    assert merged.returncode == 0, merged.stderr
    both = RrdReader(str(tmp_path / "both.rrd"))
    assert [s.recording_id for s in both.recordings()] == [r.recording_id]
    merged_entities = {c.entity_path for c in both.stream().to_chunks()}
    assert {"/__properties/run_sim", "/__properties/run_hardware"} <= merged_entities  # both files' provenance kept
    assert {"/sim/joints/commanded/left_hip", "/hardware/joints/measured/left_hip"} <= merged_entities
    # both MCAPs: the robot run's true start, the same topics for commanded angles
    for name in ("plan", "run"):
        rec = read_mcap(tmp_path / f"{name}.mcap")
        assert rec.metadata["start_time"] == "2026-05-04T03:02:01.500+00:00"
        assert schemas_by_topic(tmp_path / f"{name}.mcap")["/joints/commanded"][0] == "foxglove.JointStates"
    assert schemas_by_topic(tmp_path / "run.mcap")["/joints/measured"][0] == "foxglove.JointStates"


def test_a_robot_run_is_stamped_with_the_moment_it_started(tmp_path, pinned_time):
    """`run_session` (a constructed link, no robot): run.json records START's wall-clock time and
    both recordings carry it, though SOURCE_DATE_EPOCH pins every simulation to 2023."""
    from cpg.hardware import protocol as p
    from cpg.hardware.plan import Plan
    from cpg.hardware.session import run_session
    from test_hardware_accounting import ANGLES, FakeLink, sample

    class Robot(FakeLink):
        started = False

        def handshake(self):
            return p.HelloReply(p.PROTOCOL_VERSION, 4, 1000, 20_000, 0, 0, "constructed")

        def command(self, kind, body=b""):
            self.started = self.started or kind == p.START
            return super().command(kind, body)

        def drain_samples(self):  # the samples stream once the robot has started
            return super().drain_samples() if self.started else []

    before = datetime.now(timezone.utc)
    outcome = run_session(Robot([sample(k) for k in range(6, 20)]), Plan("table", "constructed", np.tile(ANGLES, (30, 1)),
                                                                          cyclic=True), 0.1, tmp_path)
    after = datetime.now(timezone.utc)
    assert outcome.error is None, outcome.error
    started = datetime.fromisoformat(json.loads((tmp_path / "run.json").read_text())["start_time"])
    assert before.replace(microsecond=before.microsecond // 1000 * 1000) <= started <= after
    for name in ("run", "plan"):
        assert datetime.fromisoformat(read_mcap(tmp_path / f"{name}.mcap").metadata["start_time"]) == started
    assert read_mcap(tmp_path / "run.mcap").start_ns == round(started.timestamp() * 1e3) * 10**6
