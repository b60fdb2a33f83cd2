"""The stick figure as ``foxglove.SceneUpdate`` messages, built and encoded by foxglove-sdk.

Foxglove's 3D panel draws a channel whose schema is named ``foxglove.SceneUpdate``. Every
message replaces the entities of the same id: one line strip per leg (hip, knee, foot)
and the ground line. The sagittal plane is drawn upright in Foxglove's z-up world: the
recording's (x forward, y up) becomes (x, 0, y), in frame ``sagittal`` (identity to
``world`` in the link frames of `joint_states`). The schema is the one foxglove-sdk
ships (protobuf), so nothing of Foxglove's schema is written here by hand.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

SCENE_SCHEMA_NAME = "foxglove.SceneUpdate"
FRAME_ID = "sagittal"


def _color(rgb: tuple[int, int, int]):
    from foxglove.messages import Color

    return Color(r=rgb[0] / 255, g=rgb[1] / 255, b=rgb[2] / 255, a=1.0)


def _line(points_xy: np.ndarray, rgb: tuple[int, int, int], thickness: float):
    from foxglove.messages import LinePrimitive, LinePrimitiveLineType, Point3, Pose, Quaternion, Vector3

    return LinePrimitive(
        type=LinePrimitiveLineType.LineStrip,
        pose=Pose(position=Vector3(x=0.0, y=0.0, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
        thickness=thickness, scale_invariant=False,
        points=[Point3(x=float(x), y=0.0, z=float(y)) for x, y in points_xy],
        color=_color(rgb))


def _entity(entity_id: str, ns: int, lines: list, note: str):
    from foxglove.messages import Duration, KeyValuePair, SceneEntity, Timestamp

    return SceneEntity(timestamp=Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000), frame_id=FRAME_ID,
                       id=entity_id, lifetime=Duration(sec=0, nsec=0), frame_locked=False,
                       metadata=[KeyValuePair(key="what", value=note)], lines=lines)


def stick_figure_scene(ns: int, legs: Mapping[str, np.ndarray], colors: Mapping[str, tuple[int, int, int]],
                       ground_x: tuple[float, float] | None = None) -> bytes:
    """One encoded SceneUpdate: a line strip per leg (points (3, 2) hip, knee, foot in m) and, if given, the ground."""
    from foxglove.messages import SceneUpdate

    entities = [_entity(f"{leg}_leg", ns, [_line(pts, colors[leg], 0.004)], f"{leg} leg: hip, knee, foot")
                for leg, pts in legs.items()]
    if ground_x is not None:
        ground = np.array([[ground_x[0], 0.0], [ground_x[1], 0.0]])
        entities.append(_entity("ground", ns, [_line(ground, (110, 110, 110), 0.002)], "ground, y = 0"))
    return SceneUpdate(entities=entities).encode()
