"""The MCAP half of a recording: JSON-schema channels of flat numeric messages, on a real epoch.

``log_time = publish_time = start_ns + round(t * 1e9)``: Foxglove shows the run's start
time (``start_time`` in the run metadata), and every message also carries ``t``, the exact
float seconds since the start. Floats are written with ``repr`` and read back bit-exactly.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError

from .files import AtomicFile
from .foxglove import FRAME_ID, SCENE_SCHEMA_NAME, stick_figure_scene
from .metadata import version

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

SPIKE_SCHEMA = {
    "$schema": JSON_SCHEMA_DIALECT,
    "title": "cpg.Spike",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "time of the step in which the neuron fired, s since the run start"},
        "neuron": {"type": "integer", "minimum": 0, "description": "neuron index (network file order)"},
        "label": {"type": "string", "description": "neuron name"},
    },
    "required": ["t", "neuron", "label"],
    "additionalProperties": False,
}


def number_schema(title: str, fields: Sequence[str], units: str, value_type: str = "number") -> dict[str, Any]:
    props = {"t": {"type": "number", "description": "time since the run start, s"}}
    props.update({name: {"type": value_type, "description": units} for name in fields})
    return {
        "$schema": JSON_SCHEMA_DIALECT,
        "title": title,
        "type": "object",
        "properties": props,
        "required": ["t", *fields],
        "additionalProperties": False,
    }


@dataclass
class _Channel:
    id: int
    fields: tuple[str, ...]
    sequence: int = 0


class McapSink:
    """Writes messages to a temporary file; `close` finishes it (summary, footer) and renames it into place."""

    def __init__(self, path, metadata: Mapping[str, str], start_ns: int) -> None:
        from mcap.writer import CompressionType, Writer

        self.start_ns = start_ns
        self._target = AtomicFile(path, "MCAP recording")
        self._file = self._target.open()
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"cpg {version('cpg')} (mcap {version('mcap')})")
        self._writer.add_metadata("run", dict(metadata))
        self._channels: dict[str, _Channel] = {}
        self._schema_ids: dict[str, int] = {}  # Foxglove well-known schemas, registered once per file

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        self._writer.add_metadata(name, dict(values))

    def _known(self, topic: str, fields: tuple[str, ...]) -> _Channel | None:
        """The topic's channel if it has one already; its series must be the ones first logged."""
        known = self._channels.get(topic)
        if known is not None and known.fields != fields:
            raise UserError(
                f"{topic}: series {list(fields)} differ from the ones first logged on this topic {list(known.fields)}"
            )
        return known

    def channel(self, topic: str, kind: str, schema: dict[str, Any], fields: tuple[str, ...],
                meta: Mapping[str, str]) -> _Channel:
        known = self._known(topic, fields)
        if known is not None:
            return known
        from mcap.well_known import MessageEncoding, SchemaEncoding

        schema_id = self._writer.register_schema(
            name=schema["title"], encoding=SchemaEncoding.JSONSchema, data=json.dumps(schema, separators=(",", ":")).encode()
        )
        channel_meta = {"kind": kind, "names": json.dumps(list(fields)), **meta}
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding=MessageEncoding.JSON, schema_id=schema_id, metadata=channel_meta
        )
        self._channels[topic] = _Channel(channel_id, fields)
        return self._channels[topic]

    def foxglove_channel(self, topic: str, kind: str, message_cls, fields: tuple[str, ...],
                         meta: Mapping[str, str]) -> _Channel:
        """A channel of a Foxglove well-known schema, protobuf-encoded, the schema as foxglove-sdk ships it."""
        known = self._known(topic, fields)
        if known is not None:
            return known
        from .joint_states import schema

        name, encoding, data = schema(message_cls)
        schema_id = self._schema_ids.get(name)
        if schema_id is None:
            schema_id = self._schema_ids[name] = self._writer.register_schema(name=name, encoding=encoding, data=data)
        channel_meta = {"kind": kind, "names": json.dumps(list(fields)), **meta}
        channel_id = self._writer.register_channel(topic=topic, message_encoding=encoding, schema_id=schema_id,
                                                   metadata=channel_meta)
        self._channels[topic] = _Channel(channel_id, fields)
        return self._channels[topic]

    def write_encoded(self, channel: _Channel, rel_ns: np.ndarray, messages: list[bytes]) -> None:
        for ns, data in zip((rel_ns + self.start_ns).tolist(), messages):
            self._writer.add_message(channel_id=channel.id, log_time=ns, publish_time=ns, sequence=channel.sequence,
                                     data=data)
            channel.sequence += 1

    def joint_states(self, topic: str, role: str, rel_ns: np.ndarray, names: Sequence[str], position_rad: np.ndarray,
                     velocity_rad_s: np.ndarray | None, effort_nm: np.ndarray | None) -> None:
        """foxglove.JointStates, one message per sample, one JointState per joint."""
        from foxglove.messages import JointStates

        from .joint_states import joint_states_messages

        units = "position rad, velocity rad/s, effort N m (RedBot conventions: hip + forward, knee pi = straight)"
        channel = self.foxglove_channel(topic, "joint_states", JointStates, tuple(names), {"units": units, "role": role})
        self.write_encoded(channel, rel_ns, joint_states_messages(rel_ns + self.start_ns, names, position_rad,
                                                                  velocity_rad_s, effort_nm))

    def frame_transforms(self, topic: str, rel_ns: np.ndarray, frames) -> None:
        """foxglove.FrameTransforms, one message per sample with every link frame."""
        from foxglove.messages import FrameTransforms

        from .joint_states import frame_transforms_messages

        children = tuple(child for _, child, _, _ in frames)
        channel = self.foxglove_channel(topic, "frame_transforms", FrameTransforms, children, {"units": "m, quaternion"})
        self.write_encoded(channel, rel_ns, frame_transforms_messages(rel_ns + self.start_ns, frames))

    def check_fields(self, topic: str, fields: tuple[str, ...]) -> None:
        """Refuse new series names on a known topic before anything of the call is written."""
        known = self._channels.get(topic)
        if known is not None and known.fields != fields:
            raise UserError(f"{topic}: series {list(fields)} differ from the ones first logged on this topic {list(known.fields)}")

    def write(self, channel: _Channel, rel_ns: np.ndarray, messages: list[dict[str, Any]]) -> None:
        for ns, msg in zip((rel_ns + self.start_ns).tolist(), messages):
            self._writer.add_message(
                channel_id=channel.id, log_time=ns, publish_time=ns, sequence=channel.sequence,
                data=json.dumps(msg, separators=(",", ":")).encode(),
            )
            channel.sequence += 1

    def table(self, topic: str, kind: str, title: str, units: str, t: np.ndarray, rel_ns: np.ndarray,
              names: Sequence[str], values: np.ndarray, value_type: str = "number") -> None:
        """One message per sample: {"t": s, name: value, ...} (values (S, len(names)); "integer": written as integers)."""
        fields = tuple(names)
        channel = self.channel(topic, kind, number_schema(title, fields, units, value_type), fields, {"units": units})
        if value_type == "integer":
            values = values.astype(np.int64)
        messages = [{"t": tk, **dict(zip(fields, row))} for tk, row in zip(t.tolist(), values.tolist())]
        self.write(channel, rel_ns, messages)

    def spikes(self, topic: str, t: np.ndarray, rel_ns: np.ndarray, idx: np.ndarray, names: Sequence[str]) -> None:
        channel = self.channel(topic, "spikes", SPIKE_SCHEMA, tuple(names), {"units": "s"})
        self.write(channel, rel_ns, [{"t": tk, "neuron": i, "label": names[i]} for tk, i in zip(t.tolist(), idx.tolist())])

    def scene(self, topic: str, rel_ns: np.ndarray, poses: Mapping[str, np.ndarray], colors, ground_x) -> None:
        """The stick figure as foxglove.SceneUpdate messages (one per sample, protobuf), for Foxglove's 3D panel."""
        from foxglove.messages import SceneUpdate

        channel = self.foxglove_channel(topic, "scene", SceneUpdate, tuple(poses), {"units": "m", "frame_id": FRAME_ID})
        first = channel.sequence == 0
        messages = []
        for k, ns in enumerate((rel_ns + self.start_ns).tolist()):
            legs = {leg: pts[k] for leg, pts in poses.items()}
            messages.append(stick_figure_scene(ns, legs, colors, ground_x if first and k == 0 else None))
        self.write_encoded(channel, rel_ns, messages)

    def finish(self) -> None:
        self._writer.finish()
        self._file.close()
        self._target.commit()

    def discard(self) -> None:
        self._file.close()
        self._target.discard()


__all__ = ["McapSink", "SPIKE_SCHEMA", "SCENE_SCHEMA_NAME", "number_schema"]
