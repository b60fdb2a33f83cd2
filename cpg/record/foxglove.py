"""Foxglove primitives: the stick figure as ``foxglove.SceneUpdate`` messages (JSON encoding).

Foxglove's 3D panel draws a channel whose schema is named ``foxglove.SceneUpdate``. Every
message replaces the entities of the same id: one line strip per leg (hip, knee, foot)
and the ground line. The sagittal plane is drawn upright in Foxglove's z-up world: the
recording's (x forward, y up) becomes (x, 0, y). Every field Foxglove's schema requires
is written, so the messages validate against its published JSON schema.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np


SCENE_SCHEMA_NAME = "foxglove.SceneUpdate"
FRAME_ID = "sagittal"
LINE_STRIP = 0

_NUMBER = {"type": "number"}
_VECTOR3 = {"type": "object", "properties": {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER}, "required": ["x", "y", "z"]}
_QUATERNION = {"type": "object", "properties": {k: _NUMBER for k in "xyzw"}, "required": list("xyzw")}
_COLOR = {"type": "object", "properties": {k: _NUMBER for k in "rgba"}, "required": list("rgba")}
_TIME = {"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0},
                                          "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
         "required": ["sec", "nsec"]}
_POSE = {"type": "object", "properties": {"position": _VECTOR3, "orientation": _QUATERNION},
         "required": ["position", "orientation"]}
_LINE = {
    "title": "foxglove.LinePrimitive", "type": "object",
    "properties": {"type": {"type": "integer", "enum": [0, 1, 2]}, "pose": _POSE, "thickness": _NUMBER,
                   "scale_invariant": {"type": "boolean"}, "points": {"type": "array", "items": _VECTOR3},
                   "color": _COLOR, "colors": {"type": "array", "items": _COLOR},
                   "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}},
    "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"],
}
_ENTITY_ARRAYS = ("arrows", "cubes", "spheres", "cylinders", "triangles", "texts", "models")
SCENE_UPDATE_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": SCENE_SCHEMA_NAME,
    "description": "An update to the entities displayed in a 3D scene (the fields cpg writes of Foxglove's schema)",
    "type": "object",
    "properties": {
        "deletions": {"type": "array", "maxItems": 0},
        "entities": {"type": "array", "items": {
            "title": "foxglove.SceneEntity", "type": "object",
            "properties": {
                "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"},
                "lifetime": _TIME, "frame_locked": {"type": "boolean"},
                "metadata": {"type": "array", "items": {"type": "object", "required": ["key", "value"]}},
                "lines": {"type": "array", "items": _LINE},
                **{name: {"type": "array", "maxItems": 0} for name in _ENTITY_ARRAYS},
            },
            "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "lines", *_ENTITY_ARRAYS],
        }},
    },
    "required": ["deletions", "entities"],
}


def _color(rgb: tuple[int, int, int]) -> dict[str, float]:
    return {"r": rgb[0] / 255, "g": rgb[1] / 255, "b": rgb[2] / 255, "a": 1.0}


def _line(points_xy: np.ndarray, rgb: tuple[int, int, int], thickness: float) -> dict[str, Any]:
    return {
        "type": LINE_STRIP,
        "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "thickness": thickness, "scale_invariant": False,
        "points": [{"x": float(x), "y": 0.0, "z": float(y)} for x, y in points_xy],
        "color": _color(rgb), "colors": [], "indices": [],
    }


def _entity(entity_id: str, ns: int, lines: list[dict[str, Any]], note: str) -> dict[str, Any]:
    return {
        "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
        "frame_id": FRAME_ID, "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
        "metadata": [{"key": "what", "value": note}],
        "lines": lines, **{name: [] for name in _ENTITY_ARRAYS},
    }


def stick_figure_scene(ns: int, legs: Mapping[str, np.ndarray], colors: Mapping[str, tuple[int, int, int]],
                       ground_x: tuple[float, float] | None = None) -> dict[str, Any]:
    """One SceneUpdate: a line strip per leg (points (3, 2) hip, knee, foot in m) and, if given, the ground."""
    entities = [_entity(f"{leg}_leg", ns, [_line(pts, colors[leg], 0.004)], f"{leg} leg: hip, knee, foot")
                for leg, pts in legs.items()]
    if ground_x is not None:
        ground = np.array([[ground_x[0], 0.0], [ground_x[1], 0.0]])
        entities.append(_entity("ground", ns, [_line(ground, (110, 110, 110), 0.002)], "ground, y = 0"))
    return {"deletions": [], "entities": entities}
