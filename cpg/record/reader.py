"""Reading recordings back: `read_mcap` into arrays (bit-exact), and what a damaged file still holds."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cpg.errors import UserError

from .metadata import start_ns

LEGS = ("left", "right")
LEG_POINTS = ("hip", "knee", "foot")


@dataclass
class Spikes:
    times: np.ndarray  # float64 s
    neurons: np.ndarray  # int64 index into names
    names: list[str]


@dataclass
class Traces:
    t: np.ndarray  # float64 (S,) s
    v: np.ndarray  # float64 (S, n)
    g: np.ndarray  # float64 (S, n)
    names: list[str]

    def neuron(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(v, g) of one neuron."""
        i = self.names.index(name)
        return self.v[:, i], self.g[:, i]


@dataclass
class Series:
    t: np.ndarray  # float64 (S,) s
    values: dict[str, np.ndarray]
    units: str


@dataclass
class Recording:
    """An MCAP recording loaded into arrays (see `read_mcap`)."""

    path: str
    metadata: dict[str, str]  # the "run" record
    source: str
    start_ns: int = 0  # the run's start, ns since 1970: log_times - start_ns = round(t * 1e9)
    other_metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    spikes: Spikes | None = None
    traces: Traces | None = None
    joints: Series | None = None
    legs: dict[str, np.ndarray] | None = None  # leg -> (S, 3, 2) hip, knee, foot xy, m
    legs_t: np.ndarray | None = None
    scalars: dict[str, Series] = field(default_factory=dict)  # topic -> series
    sensors: dict[str, Series] = field(default_factory=dict)  # standard topic (/sensors/switches, ...) -> series
    contacts: Series | None = None  # /contacts: <leg>_normal, <leg>_tangential (N)
    log_times: dict[str, np.ndarray] = field(default_factory=dict)  # topic -> int64 ns since 1970


def damage_report(path: Path) -> str:
    """What a file that the indexed reader refuses still holds, read record by record from the start."""
    from mcap import records
    from mcap.stream_reader import StreamReader

    size = path.stat().st_size
    seen: dict[str, int] = {}
    topics: dict[int, str] = {}
    last_ns = None
    got_footer = got_data_end = False
    try:
        with open(path, "rb") as stream:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, records.Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, records.Message):
                    topic = topics.get(record.channel_id, f"channel {record.channel_id}")
                    seen[topic] = seen.get(topic, 0) + 1
                    last_ns = record.log_time if last_ns is None else max(last_ns, record.log_time)
                elif isinstance(record, records.DataEnd):
                    got_data_end = True
                elif isinstance(record, records.Footer):
                    got_footer = True
            stopped = None
    except Exception as exc:  # noqa: BLE001 - any failure is where the damage starts
        stopped = type(exc).__name__
    if stopped is None and got_footer:
        return f"{size} bytes with a complete footer, but the index is unreadable"
    if not seen and not topics:
        return f"{size} bytes, no readable record (not an MCAP file, or cut inside its header)"
    missing = [name for name, ok in (("the end of the data section", got_data_end), ("the summary and footer", got_footer))
               if not ok]
    held = ", ".join(f"{n} on {topic}" for topic, n in sorted(seen.items())) or "no messages"
    return (f"truncated after {size} bytes (the writer did not finish): missing {' and '.join(missing)}; "
            f"readable before the cut: {held}" + ("" if last_ns is None else f", last log time {last_ns} ns"))


def read_mcap(path: str | Path) -> Recording:
    """Load a recording written by `Recorder` back into arrays, bit-exact."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    path = Path(path)
    try:
        stream = open(path, "rb")
    except OSError as exc:
        raise UserError(f"{path}: cannot open recording ({exc.strerror})") from None
    messages: dict[str, list[dict[str, Any]]] = {}
    log_times: dict[str, list[int]] = {}
    channels: dict[str, Any] = {}
    records: dict[str, dict[str, str]] = {}
    with stream:
        try:
            reader = make_reader(stream)
            for rec in reader.iter_metadata():
                records[rec.name] = dict(rec.metadata)
            for _, channel, message in reader.iter_messages(log_time_order=False):
                channels.setdefault(channel.topic, channel)
                if channel.message_encoding == "json":  # the foxglove protobuf channels: Foxglove's or rerun's reader
                    messages.setdefault(channel.topic, []).append(json.loads(message.data))
                log_times.setdefault(channel.topic, []).append(message.log_time)
            summary = reader.get_summary()
        except (McapError, ValueError, OSError, EOFError, KeyError, AssertionError):
            raise UserError(f"{path}: not a readable MCAP recording: {damage_report(path)}") from None
    if summary is not None:
        for channel in summary.channels.values():
            channels.setdefault(channel.topic, channel)
    if "run" not in records:
        raise UserError(f"{path}: no 'run' metadata record; was it written by cpg.record?")
    meta = records.pop("run")
    out = Recording(path=str(path), metadata=meta, source=meta.get("source", "sim"), start_ns=start_ns(meta),
                    other_metadata=records)
    out.log_times = {topic: np.asarray(ns, dtype=np.int64) for topic, ns in log_times.items()}
    for topic, channel in channels.items():
        kind = channel.metadata.get("kind")
        names = json.loads(channel.metadata.get("names", "[]"))
        rows = messages.get(topic, [])
        if channel.message_encoding != "json":  # foxglove.SceneUpdate, JointStates, FrameTransforms
            continue
        t = np.array([row["t"] for row in rows], dtype=np.float64)
        if kind == "spikes":
            out.spikes = Spikes(t, np.array([row["neuron"] for row in rows], dtype=np.int64), names)
            continue
        table = np.array([[row[name] for name in names] for row in rows], dtype=np.float64).reshape(len(rows), len(names))
        if kind in ("neuron_v", "neuron_g"):
            if out.traces is None:
                out.traces = Traces(t, np.empty((0, 0)), np.empty((0, 0)), names)
            setattr(out.traces, kind[-1], table)
        elif kind == "joints":
            out.joints = Series(t, dict(zip(names, table.T)), channel.metadata.get("units", ""))
        elif kind == "legs":
            legs = sorted({name.split("_", 1)[0] for name in names}, key=LEGS.index)
            out.legs = {leg: table[:, [names.index(f"{leg}_{p}_{a}") for p in LEG_POINTS for a in "xy"]].reshape(-1, 3, 2)
                        for leg in legs}
            out.legs_t = t
        elif kind == "scalars":
            out.scalars[topic] = Series(t, dict(zip(names, table.T)), channel.metadata.get("units", ""))
        elif kind in ("switches", "adc_counts", "sensor_angles"):
            out.sensors[topic] = Series(t, dict(zip(names, table.T)), channel.metadata.get("units", ""))
        elif kind == "contacts":
            out.contacts = Series(t, dict(zip(names, table.T)), channel.metadata.get("units", ""))
    return out
