"""What a viewer shows: every recording opened with the official readers (mcap, rerun), colours,
the v axis, the stick figure's bounds and ground, Foxglove's SceneUpdate primitives, real log times."""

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

from cpg.model.network import Connection, Network, Neuron
from cpg.record import SOURCES, Recorder, record_simulation, run_metadata
from cpg.sim.kernel import simulate

RERUN = Path(sys.executable).with_name("rerun")
HCO_NEURON = dict(vthresh=0.4, a=10.0, b=20.0, ginc=0.015, d=-25.94, tau=1.63)  # table04's IFA half-centre
HCO = Network(
    neurons=(Neuron("CPG1", **HCO_NEURON), Neuron("CPG2", **HCO_NEURON)),
    connections=(Connection("CPG1", "CPG2", -2000.0), Connection("CPG2", "CPG1", -2000.0)),
    name="hco_table04",
)
EPOCH_S = 1_700_000_000
# Foxglove's published schema (foxglove.SceneUpdate): the fields of every SceneEntity and LinePrimitive
FOXGLOVE_ENTITY_REQUIRED = {"timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows", "cubes",
                            "spheres", "cylinders", "lines", "triangles", "texts", "models"}
FOXGLOVE_LINE_REQUIRED = {"type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"}


@pytest.fixture(autouse=True)
def pinned_time(monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", str(EPOCH_S))


def walking_legs(n: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Hips at (0, 0.19), feet swinging between x = -0.08 and 0.08 on the ground (y = 0)."""
    t = np.arange(n) * 0.02
    swing = 0.08 * np.sin(2 * np.pi * t)
    legs = {}
    for leg, sign in (("left", 1.0), ("right", -1.0)):
        pts = np.zeros((n, 3, 2))
        pts[:, 0] = (0.0, 0.19)
        pts[:, 1, 0], pts[:, 1, 1] = 0.5 * sign * swing + 0.01, 0.095
        pts[:, 2, 0], pts[:, 2, 1] = sign * swing, np.where(sign * swing < 0, 0.0, 0.02)
        legs[leg] = pts
    return t, legs


def record_all(directory: Path, source: str) -> tuple[Path, Path]:
    """Every kind of data a run records, for one source."""
    names = [f"N{k}" for k in range(12)]
    t = np.arange(400) * 0.002
    v = np.tile(np.linspace(-0.5, 0.4, 400)[:, None], (1, 12))
    v[100:200, 3] = -1e5  # an inhibitory excursion
    tl, legs = walking_legs(100)
    mcap, rrd = directory / f"{source}.mcap", directory / f"{source}.rrd"
    with Recorder(mcap, rrd, source=source, metadata=run_metadata("looks", source=source)) as rec:
        rec.log_spikes(t[[5, 50, 51]], [0, 11, 3], names)
        rec.log_traces(t, v, np.abs(v) * 1e-3, names)
        rec.log_joint_angles(tl, {"left_hip": 20 * np.sin(tl), "left_knee": 170 + 5 * np.cos(tl)})
        rec.log_stick_figure(tl, legs)
        rec.log_scalars(tl, "adc", {"counts": np.arange(100.0)}, units="counts")
    return mcap, rrd


def blueprint_values(rrd: Path, component: str) -> dict[str, list]:
    """Per view origin, one blueprint component (ScalarAxis:range, ViewBlueprint:display_name, ...)."""
    reader = RrdReader(str(rrd))
    by_view: dict[str, dict] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        view = chunk.entity_path.split("/")[2] if chunk.entity_path.startswith("/view/") else None
        if view is None:
            continue
        for key, values in chunk.to_record_batch().to_pydict().items():
            by_view.setdefault(view, {})[key] = values[-1]
    return {v["ViewBlueprint:space_origin"][0]: by_view[k].get(component) for k, v in by_view.items()
            if "ViewBlueprint:space_origin" in v}


def static_components(rrd: Path) -> dict[str, dict]:
    out: dict[str, dict] = {}
    for chunk in RrdReader(str(rrd)).stream().to_chunks():
        if chunk.is_static:
            out.setdefault(chunk.entity_path, {}).update({k: v[-1] for k, v in chunk.to_record_batch().to_pydict().items()})
    return out


@pytest.mark.parametrize("source", SOURCES)
def test_every_recording_opens_with_the_official_readers(tmp_path, source):
    mcap, rrd = record_all(tmp_path, source)
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        decoded = sum(1 for _, c, m in reader.iter_messages() if c.message_encoding == "json" and json.loads(m.data) is not None)
        # the JSON channels decode as JSON; the scene, joint states and frames are protobuf (read by rerun below)
        assert summary.statistics.message_count == decoded + 100 * 3 == 3 + 400 * 2 + 100 * 4 + 100 * 2
    role = "commanded" if source in ("sim", "firmware") else "measured"
    assert topics == {f"/{source}/{g}" for g in ("spikes", "neurons/v", "neurons/g", "joints", "robot/legs", "robot/scene", "adc")
                      } | {f"/joints/{role}", "/transforms"}  # the foxglove.JointStates and FrameTransforms (protobuf)
    rec = RrdReader(str(rrd))
    assert [s.application_id for s in rec.recordings()] == ["cpg"] and len(rec.blueprints()) == 1
    entities = {c.entity_path for c in rec.stream().to_chunks()}
    assert {f"/{source}/{g}" for g in ("spikes", "neurons/v", "neurons/g", f"joints/{role}/left_hip", "robot/left",
                                         "robot/right", "robot/ground", "adc")} <= entities
    verify = subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_mcap_log_times_are_on_the_run_start_epoch(tmp_path):
    mcap, _ = record_all(tmp_path, "sim")
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        first = next(m for _, c, m in reader.iter_messages() if c.topic == "/sim/neurons/v")
    assert datetime.fromtimestamp(stats.message_start_time / 1e9, timezone.utc).year == 2023  # not 1970
    assert stats.message_start_time == EPOCH_S * 10**9
    assert first.log_time == EPOCH_S * 10**9 + round(json.loads(first.data)["t"] * 1e9)
    assert stats.message_end_time == EPOCH_S * 10**9 + round(99 * 0.02 * 1e9)  # the last stick-figure sample


def test_each_series_has_its_own_colour(tmp_path):
    _, rrd = record_all(tmp_path, "sim")
    static = static_components(rrd)
    for entity, style in (("/sim/neurons/v", "SeriesLines"), ("/sim/neurons/g", "SeriesLines"), ("/sim/spikes", "SeriesPoints")):
        colors = static[entity][f"{style}:colors"]
        assert len(colors) == 12 and len(set(colors)) == 12, entity
    result = simulate(HCO, 1.0, traces=True)
    record_simulation(result, HCO, rrd_path=tmp_path / "hco.rrd")
    cpg1, cpg2 = static_components(tmp_path / "hco.rrd")["/sim/neurons/v"]["SeriesLines:colors"]
    assert cpg1 != cpg2  # the half-centre's two neurons no longer share a colour


def test_v_axis_keeps_the_threshold_visible_and_names_the_clipped_excursion(tmp_path):
    _, rrd = record_all(tmp_path, "sim")
    lo, hi = blueprint_values(rrd, "ScalarAxis:range")["/sim/neurons/v"][0]
    assert -10 < lo < -0.5 and 0.4 < hi < 1.0  # the -1e5 excursion does not set the scale
    title = blueprint_values(rrd, "ViewBlueprint:display_name")["/sim/neurons/v"][0]
    assert "clipped" in title and "-1e+05" in title and "2 % of samples" in title  # 100 of 400 x 12 samples
    # a run without excursions keeps its whole range
    result = simulate(HCO, 1.0, traces=True)
    record_simulation(result, HCO, rrd_path=tmp_path / "hco.rrd")
    lo, hi = blueprint_values(tmp_path / "hco.rrd", "ScalarAxis:range")["/sim/neurons/v"][0]
    assert lo <= result.v.min() and hi >= result.v.max()
    assert "clipped" not in blueprint_values(tmp_path / "hco.rrd", "ViewBlueprint:display_name")["/sim/neurons/v"][0]


def test_stick_figure_has_fixed_bounds_around_every_pose_and_a_ground_line(tmp_path):
    _, rrd = record_all(tmp_path, "sim")
    _, legs = walking_legs(100)
    bounds = blueprint_values(rrd, "VisualBounds2D:range")["/sim/robot"][0]
    x0, x1 = bounds["x_range"]
    y0, y1 = bounds["y_range"]  # rerun draws +y down: the stored y is -height
    pts = np.concatenate(list(legs.values()))
    assert x0 < pts[..., 0].min() and x1 > pts[..., 0].max()
    assert y0 < -pts[..., 1].max() and y1 > 0  # hips and ground inside
    ground = static_components(rrd)["/sim/robot/ground"]["LineStrips2D:strips"][0]
    (gx0, gy0), (gx1, gy1) = ground
    assert gy0 == gy1 == 0.0 and gx0 <= pts[..., 0].min() and gx1 >= pts[..., 0].max()


def test_stick_figure_as_foxglove_scene_update(tmp_path):
    mcap, _ = record_all(tmp_path, "sim")
    _, legs = walking_legs(100)
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        scene = [(s, m) for s, c, m in reader.iter_messages() if c.topic == "/sim/robot/scene"]
    # Foxglove's own schema as foxglove-sdk ships it (protobuf), decoded here by rerun's MCAP importer
    assert {s.name for s, _ in scene} == {"foxglove.SceneUpdate"} and {s.encoding for s, _ in scene} == {"protobuf"}
    rows = sorted((row for chunk in McapReader(str(mcap)).stream().to_chunks()
                   if chunk.entity_path == "/sim/robot/scene" and "message_log_time" in chunk.timeline_names
                   for row in chunk.to_record_batch().to_pylist()), key=lambda r: r["message_log_time"])
    assert len(rows) == len(scene) == 100
    for k, ((_, message), row) in enumerate(zip(scene, rows)):
        (update,) = row["foxglove.SceneUpdate:message"]
        by_id = {e["id"]: e for e in update["entities"]}
        for entity in by_id.values():
            assert FOXGLOVE_ENTITY_REQUIRED <= set(entity) and entity["frame_id"] == "sagittal"
            assert all(FOXGLOVE_LINE_REQUIRED <= set(line) for line in entity["lines"])
            assert all(line["type"]["name"] == "LINE_STRIP" for line in entity["lines"])
            assert entity["timestamp"]["seconds"] * 10**9 + entity["timestamp"]["nanos"] == message.log_time
            assert entity["lifetime"] == {"seconds": 0, "nanos": 0}
        for leg in ("left", "right"):
            points = by_id[f"{leg}_leg"]["lines"][0]["points"]
            # the sagittal plane upright in Foxglove's z-up world: (x, y) -> (x, 0, y)
            np.testing.assert_array_equal([[p["x"], p["z"]] for p in points], legs[leg][k])
            assert all(p["y"] == 0.0 for p in points)
        if k == 0:
            ground = by_id["ground"]["lines"][0]["points"]
            assert [p["z"] for p in ground] == [0.0, 0.0]
        else:
            assert "ground" not in by_id  # sent once, kept by Foxglove (lifetime 0)
