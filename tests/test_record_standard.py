"""The standard channels (issue 26 item 1): a physics run and a robot run (the virtual RedBot behind the
physics plant, `cpg hw run --plant physics`) carry the same topics with the same schema names, fields and
units; the files open in the readers Foxglove and rerun use. Oracles: the journal's own ADC counts and
the nominal mapping for the robot; the trajectory's forces and the switch rule written out here for physics."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from rerun.chunk import McapReader

from cpg.errors import UserError
from cpg.record import Recorder, read_mcap, run_metadata

ROOT = Path(__file__).resolve().parents[1]
JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
SWITCHES = ("left_foot", "right_foot", "left_shin", "right_shin")  # thesis table03
STANDARD = ("/joints/commanded", "/joints/measured", "/transforms", "/sensors/switches", "/sensors/adc", "/sensors/angles")


def channels(path) -> dict[str, tuple[str, str, str, str]]:
    """topic -> (schema name, message encoding, units, field names) as the plain mcap reader sees them."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return {c.topic: (summary.schemas[c.schema_id].name, c.message_encoding, c.metadata.get("units"), c.metadata.get("names"))
            for c in summary.channels.values()}


def rerun_entities(path) -> set[str]:
    return {chunk.entity_path for chunk in McapReader(str(path)).stream().to_chunks()}


def efforts(path) -> list:
    """The /joints/measured efforts rerun's MCAP importer decodes (foxglove.JointStates, protobuf)."""
    out = []
    for chunk in McapReader(str(path)).stream().to_chunks():
        if chunk.entity_path == "/joints/measured" and "message_log_time" in chunk.timeline_names:
            for row in chunk.to_record_batch().to_pylist():
                (message,) = row["foxglove.JointStates:message"]
                out += [j["effort"] for j in message["joints"]]
    return out


@pytest.fixture(scope="module")
def sim():
    from cpg.physics import Simulator
    from cpg.robot import load_geometry, load_servos

    return Simulator(load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv"),
                     load_servos(ROOT / "data" / "thesis" / "table01_servos.csv"))


def _angles(ticks: int) -> np.ndarray:
    phase = 2 * np.pi * np.arange(ticks) / 33
    return np.stack([20 * np.sin(phase), 150 + 25 * np.cos(phase), -20 * np.sin(phase), 150 - 25 * np.cos(phase)], axis=1)


@pytest.fixture(scope="module")
def recordings(sim, tmp_path_factory):
    """(physics.mcap, its trajectory, the robot's run.mcap, its journal samples) of the same walking table."""
    from cpg.hardware.journal import read_journal
    from cpg.hardware.link import Link, open_port
    from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings
    from cpg.hardware.plan import load_table
    from cpg.hardware.session import run_session
    from cpg.hardware.virtual import VirtualRobot
    from cpg.physics import Commands
    from cpg.physics.recording import record_physics

    tmp = tmp_path_factory.mktemp("standard")
    angles = _angles(50)
    traj = sim.run(Commands(angles, 0.02))
    record_physics(traj, tmp / "physics.mcap", tmp / "physics.rrd", run_metadata("t", source="physics"))
    table = tmp / "table.csv"
    pd.DataFrame({"tick": np.arange(33), **{f"{j}_deg": _angles(33)[:, k] for k, j in enumerate(JOINTS)}}).to_csv(table, index=False)
    with VirtualRobot("host", plant="physics", physics_plant=PhysicsPlant(sim, SensorSettings(adc_noise_counts=0.0))) as robot:
        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_table(table), 1.2, tmp / "run", record=True)
        robot.plant_loop.close()
    assert outcome.ended == "duration" and outcome.lost == 0
    return tmp / "physics.mcap", traj, tmp / "run" / "run.mcap", read_journal(tmp / "run").samples


def test_physics_and_robot_recordings_have_the_same_standard_topics_schemas_and_units(recordings):
    physics, _, robot, _ = recordings
    a, b = channels(physics), channels(robot)
    for topic in STANDARD:
        assert topic in a and topic in b, topic
        assert a[topic] == b[topic], topic  # schema name, encoding, units and fields alike
    assert {topic: a[topic][0] for topic in STANDARD} == {
        "/joints/commanded": "foxglove.JointStates", "/joints/measured": "foxglove.JointStates",
        "/transforms": "foxglove.FrameTransforms", "/sensors/switches": "cpg.Switches", "/sensors/adc": "cpg.AdcCounts",
        "/sensors/angles": "cpg.SensorAngles"}
    assert json.loads(a["/sensors/switches"][3]) == list(SWITCHES)
    assert json.loads(a["/sensors/adc"][3]) == json.loads(a["/sensors/angles"][3]) == list(JOINTS)
    # contacts: only physics knows the forces; a schema of its own name
    assert a["/contacts"][0] == "cpg.FootContacts" and a["/contacts"][2].startswith("N")
    assert "/contacts" not in b
    # each standard JSON schema name belongs to one topic (one message body) in each file
    for chans in (a, b):
        own = [name for name, *_ in chans.values()]
        for topic in ("/sensors/switches", "/sensors/adc", "/sensors/angles", "/contacts"):
            if topic in chans:
                assert own.count(chans[topic][0]) == 1, topic


def test_the_files_open_in_rerun_and_carry_the_torque_where_the_source_knows_it(recordings):
    physics, traj, robot, _ = recordings
    for path in (physics, robot):
        assert set(STANDARD) <= rerun_entities(path)
    assert "/contacts" in rerun_entities(physics)
    # the .rrd files: the same series under each source (so two bodies' files open together without a clash)
    from rerun.chunk import RrdReader

    for path, source in ((physics, "physics"), (robot, "hardware")):
        entities = {c.entity_path for c in RrdReader(str(path.with_suffix(".rrd"))).stream().to_chunks()}
        assert {f"/{source}/sensors/{what}" for what in ("switches", "adc", "angles")} <= entities, entities
    assert "/physics/foot_contacts" in {c.entity_path for c in RrdReader(str(physics.with_suffix(".rrd"))).stream().to_chunks()}
    measured = efforts(physics)  # physics: the servo torque, N m
    at = slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)
    np.testing.assert_array_equal(measured, traj.torque_nm[at].ravel())
    assert set(efforts(robot)) == {None}  # the robot does not know its torque: unset, never 0


def test_standard_values_match_their_sources(recordings):
    from cpg.robot.servos import ADC_CENTRE, ADC_MAX, ADC_SPAN_DEG, NEUTRAL_DEG

    physics, traj, robot, samples = recordings
    at = slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)
    p = read_mcap(physics)
    np.testing.assert_array_equal(p.contacts.values["left_normal"], traj.normal_force_n[at, 0])
    np.testing.assert_array_equal(p.contacts.values["right_tangential"], traj.tangential_force_n[at, 1])
    switches = p.sensors["/sensors/switches"].values
    np.testing.assert_array_equal(switches["right_foot"], (traj.normal_force_n[at, 1] > 0.1).astype(float))
    assert not switches["left_shin"].any() and 0 < switches["left_foot"].sum() < len(switches["left_foot"])
    for k, joint in enumerate(JOINTS):  # noise-free pots: within half a count of the angle reached
        counts = p.sensors["/sensors/adc"].values[joint]
        exact = ADC_CENTRE + (traj.joint_deg[at, k] - NEUTRAL_DEG[k]) * ADC_MAX / ADC_SPAN_DEG
        assert np.all(np.abs(counts - exact) <= 0.5) and np.all(counts == np.rint(counts))
    r = read_mcap(robot)
    for k, joint in enumerate(JOINTS):
        np.testing.assert_array_equal(r.sensors["/sensors/adc"].values[joint], samples[f"adc_{joint}"])
        np.testing.assert_allclose(r.sensors["/sensors/angles"].values[joint],
                                   NEUTRAL_DEG[k] + (samples[f"adc_{joint}"] - 512) * 270 / 1023, rtol=0, atol=1e-12)
    for k, name in enumerate(SWITCHES):
        np.testing.assert_array_equal(r.sensors["/sensors/switches"].values[name], (samples["switches"] >> k) & 1)
    with open(robot, "rb") as f:  # integers in the JSON: counts and switch states are whole numbers
        first = next(json.loads(m.data) for _, c, m in make_reader(f).iter_messages() if c.topic == "/sensors/adc")
    assert all(isinstance(first[j], int) for j in JOINTS)


def test_bad_sensor_and_contact_arguments_are_one_line_errors_and_write_nothing(tmp_path):
    t = np.arange(4) * 0.02
    zeros = {name: np.zeros(4) for name in SWITCHES}
    with Recorder(tmp_path / "x.mcap", None, source="physics", metadata=run_metadata("t", source="physics")) as rec:
        with pytest.raises(UserError, match="give switches, adc_counts or angles_deg"):
            rec.log_sensors(t)
        with pytest.raises(UserError, match=r"/sensors/switches: switches must name \['left_foot'"):
            rec.log_sensors(t, switches={"left_foot": np.zeros(4)})
        with pytest.raises(UserError, match="0 \\(open\\) or 1 \\(closed\\), got 0.5"):
            rec.log_sensors(t, switches={**zeros, "right_shin": [0, 0.5, 0, 0]})
        with pytest.raises(UserError, match="whole numbers 0 .. 1023, got 1024"):
            rec.log_sensors(t, switches=zeros, adc_counts={j: [512, 512, 1024, 0] for j in JOINTS})
        with pytest.raises(UserError, match="has shape"):
            rec.log_sensors(t, angles_deg={j: np.zeros(3) for j in JOINTS})
        with pytest.raises(UserError, match="must map legs"):
            rec.log_contacts(t, {"middle": np.zeros(4)}, {"middle": np.zeros(4)})
        with pytest.raises(UserError, match="give the same"):
            rec.log_contacts(t, {"left": np.zeros(4)}, {"right": np.zeros(4)})
        rec.log_sensors(t, switches=zeros)
        rec.log_contacts(t, {"left": np.zeros(4)}, {"left": np.zeros(4)})
        with pytest.raises(UserError, match="differ from the ones first logged"):
            rec.log_contacts(t, {"right": np.zeros(4)}, {"right": np.zeros(4)})
        with pytest.raises(UserError, match="whole numbers"):  # a bad adc table stops the whole call: no switches either
            rec.log_sensors(t, switches=zeros, adc_counts={j: [0.5] * 4 for j in JOINTS})
        with pytest.raises(UserError, match=r"/sensors/switches: times start at 0.06 s, not after the 0.06 s already logged"):
            rec.log_sensors(t + 0.06, switches=zeros)  # the same samples twice (two writers of one run's sensors)
        rec.log_sensors(t + 0.08, switches=zeros)  # the next batch continues
    rec = read_mcap(tmp_path / "x.mcap")
    assert list(rec.sensors) == ["/sensors/switches"] and len(rec.sensors["/sensors/switches"].t) == 8  # the failed calls wrote nothing
    assert list(rec.contacts.values) == ["left_normal", "left_tangential"] and len(rec.contacts.t) == 4
