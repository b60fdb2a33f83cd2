"""One recorder for every run, simulated or on hardware: MCAP for Foxglove, .rrd for rerun.

A `Recorder` fans each logged series out to both files with the same names: MCAP topic
``/<source>/<group>`` and rerun entity ``<source>/<group>``, where source is "sim" or "hw".
Times are seconds since the run start; in MCAP they become ``log_time`` in integer ns
(``round(t * 1e9)``), on rerun's ``sim_time`` duration timeline the same ns.

MCAP messages are compact JSON objects with flat numeric fields (Foxglove's plot panel
plots them by path, e.g. ``/sim/neurons/v.CPG1``). Every field also carries ``t`` in
seconds as a JSON number: Python writes floats with ``repr``, which reads back bit-exactly,
so `read_mcap` returns the very arrays that were logged. MCAP output is byte-identical for
identical runs once the start time is pinned with ``SOURCE_DATE_EPOCH`` (see
`run_metadata`); .rrd files are not (rerun stamps rows with time-based ids).
Topics, fields and entities are documented in docs/recordings.md.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import math
import os
import platform
import re
import subprocess
import uuid
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import UserError

SOURCES = ("sim", "hw")
LEGS = ("left", "right")
LEG_POINTS = ("hip", "knee", "foot")
TIMELINE = "sim_time"
#: Versions recorded with every run (distribution names as pip knows them).
VERSIONED_PACKAGES = ("cpg", "numpy", "numba", "mcap", "rerun-sdk")
#: Topic groups written by the dedicated log_* methods; log_scalars may not reuse them.
RESERVED_GROUPS = ("spikes", "neurons", "joints", "robot")
JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"
_TOPIC_SEGMENT = re.compile(r"^[A-Za-z0-9_]+$")
_LEG_COLORS = {"left": (31, 119, 180), "right": (214, 39, 40)}


# --------------------------------------------------------------------------- metadata


def _open_for_writing(path: Path, what: str):
    """`path` opened "wb" (parent directories created); an OSError becomes a one-line `UserError`."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return open(path, "wb")
    except OSError as exc:
        culprit = f": {exc.filename}" if exc.filename and str(exc.filename) != str(path) else ""
        raise UserError(f"{path}: cannot write {what} ({exc.strerror or exc}{culprit})") from None


def _canonical_json(value: Any, what: str) -> str:
    def refuse(obj: Any) -> Any:
        raise UserError(f"{what}: value {obj!r} of type {type(obj).__name__} cannot be written as JSON")

    try:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False, default=refuse)
    except ValueError as exc:  # NaN / inf
        raise UserError(f"{what}: {exc}") from None


def config_hash(config: Any) -> str:
    """sha256 of the canonical JSON of `config` (sorted keys, no spaces): equal configs, equal hashes."""
    return hashlib.sha256(_canonical_json(config, "config").encode()).hexdigest()


def start_time() -> datetime:
    """The run's start: ``SOURCE_DATE_EPOCH`` (integer s since 1970, reproducible builds) if set, else now."""
    pinned = os.environ.get("SOURCE_DATE_EPOCH")
    if pinned is None:
        return datetime.now(timezone.utc)
    try:
        return datetime.fromtimestamp(int(pinned), timezone.utc)
    except (ValueError, OverflowError, OSError):
        raise UserError(f"environment variable SOURCE_DATE_EPOCH must be integer seconds since 1970, got {pinned!r}") from None


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args], cwd=Path(__file__).resolve().parent, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def run_metadata(
    stage: str,
    config: Any = None,
    seed: int | None = None,
    extra: Mapping[str, Any] | None = None,
    *,
    source: str = "sim",
) -> dict[str, str]:
    """Provenance of one run as flat str -> str (MCAP metadata records allow nothing else).

    Keys: stage, source, config_sha256 ("none" without a config), seed ("none"), git_commit
    and git_dirty ("unknown" outside a checkout), python, version_<package> for
    `VERSIONED_PACKAGES` (dashes become underscores), start_time (ISO 8601, UTC), then
    `extra`, whose keys may not shadow these.
    """
    if source not in SOURCES:
        raise UserError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no") if commit else None
    meta = {
        "stage": str(stage),
        "source": source,
        "config_sha256": "none" if config is None else config_hash(config),
        "seed": "none" if seed is None else str(seed),
        "git_commit": commit or "unknown",
        "git_dirty": "unknown" if status is None else ("true" if status else "false"),
        "python": platform.python_version(),
        **{f"version_{p.replace('-', '_')}": _version(p) for p in VERSIONED_PACKAGES},
        "start_time": start_time().isoformat(timespec="milliseconds"),
    }
    for key, value in (extra or {}).items():
        if not isinstance(key, str) or not key:
            raise UserError(f"run metadata: extra keys must be non-empty strings, got {key!r}")
        if key in meta:
            raise UserError(f"run metadata: extra key {key!r} would overwrite the standard field of that name")
        meta[key] = value if isinstance(value, str) else _canonical_json(value, f"run metadata field {key!r}")
    return meta


# --------------------------------------------------------------------------- argument checks


def _times(t_s: Any, what: str) -> tuple[np.ndarray, np.ndarray]:
    """(seconds as float64, log_time as int64 ns) after checking they are finite, >= 0, non-decreasing."""
    t = np.asarray(t_s, dtype=np.float64)
    if t.ndim != 1:
        raise UserError(f"{what}: times must be a 1-D array, got shape {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t) | (t < 0))
    if len(bad):
        raise UserError(f"{what}: time {t[bad[0]]!r} at index {bad[0]} is not a finite number of seconds >= 0")
    back = np.flatnonzero(np.diff(t) < 0)
    if len(back):
        k = back[0] + 1
        raise UserError(f"{what}: times go backwards at index {k} ({t[k - 1]!r} -> {t[k]!r} s)")
    return t, np.rint(t * 1e9).astype(np.int64)


def _finite_array(values: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != shape:
        raise UserError(f"{what}: expected shape {shape} (samples x series), got {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        raise UserError(f"{what}: value {arr[tuple(bad[0])]!r} at index {tuple(int(i) for i in bad[0])} is not finite")
    return arr


def _names(names: Sequence[str], what: str) -> list[str]:
    names = list(names)
    for name in names:
        if not isinstance(name, str) or not name:
            raise UserError(f"{what}: every name must be a non-empty string, got {name!r}")
        if name == "t":
            raise UserError(f"{what}: 't' is the time field of every message and cannot name a series")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise UserError(f"{what}: name(s) {', '.join(map(repr, dup))} given more than once")
    if not names:
        raise UserError(f"{what}: no series given")
    return names


# --------------------------------------------------------------------------- the recorder


def _number_schema(title: str, fields: Sequence[str], units: str) -> dict[str, Any]:
    props = {"t": {"type": "number", "description": "time since the run start, s"}}
    props.update({name: {"type": "number", "description": units} for name in fields})
    return {
        "$schema": JSON_SCHEMA_DIALECT,
        "title": title,
        "type": "object",
        "properties": props,
        "required": ["t", *fields],
        "additionalProperties": False,
    }


SPIKE_SCHEMA = {
    "$schema": JSON_SCHEMA_DIALECT,
    "title": "cpg.Spike",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "time of the step in which the neuron fired, s"},
        "neuron": {"type": "integer", "minimum": 0, "description": "neuron index (network file order)"},
        "label": {"type": "string", "description": "neuron name"},
    },
    "required": ["t", "neuron", "label"],
    "additionalProperties": False,
}


@dataclass
class _Channel:
    id: int
    fields: tuple[str, ...]
    sequence: int = 0


class Recorder:
    """Writes one run to an MCAP file and/or a rerun .rrd file; use as a context manager.

    ``metadata`` (from `run_metadata`) becomes the MCAP metadata record "run" and the rerun
    recording property "run"; its "source", if present, must agree with ``source``.
    Every log_* call may be repeated (e.g. per hardware tick batch); later calls on the same
    topic must use the same series names. ``recording_id`` defaults to a UUID derived from
    the metadata and the .rrd file name, so re-running a stage reuses the id while two
    recordings of one stage stay distinct in the viewer.
    """

    def __init__(
        self,
        mcap_path: str | Path | None = None,
        rrd_path: str | Path | None = None,
        *,
        source: str = "sim",
        metadata: Mapping[str, str] | None = None,
        app_id: str = "cpg",
        recording_id: str | None = None,
    ) -> None:
        if source not in SOURCES:
            raise UserError(f"recorder: source must be one of {', '.join(SOURCES)}, got {source!r}")
        if mcap_path is None and rrd_path is None:
            raise UserError("recorder: give an mcap_path, an rrd_path or both")
        meta = dict(run_metadata("unspecified", source=source) if metadata is None else metadata)
        for key, value in meta.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise UserError(f"recorder: metadata must map str to str; {key!r}: {value!r} does not")
        if meta.setdefault("source", source) != source:
            raise UserError(f"recorder: metadata says source {meta['source']!r} but the recorder writes {source!r}")
        self.source = source
        self.metadata = meta
        self._channels: dict[str, _Channel] = {}
        self._entities: dict[str, str] = {}  # entity path -> view kind ("series" | "raster" | "robot")
        self._closed = False
        self._mcap_file = self._mcap = self._rrd = None
        if mcap_path is not None:
            from mcap.writer import CompressionType, Writer

            self._mcap_file = _open_for_writing(Path(mcap_path), "MCAP recording")
            self._mcap = Writer(self._mcap_file, compression=CompressionType.ZSTD)
            self._mcap.start(profile="", library=f"cpg {_version('cpg')} (mcap {_version('mcap')})")
            self._mcap.add_metadata("run", meta)
        if rrd_path is not None:
            try:
                self._open_rrd(Path(rrd_path), app_id, recording_id)
            except BaseException:
                if self._mcap_file is not None:
                    self._mcap_file.close()
                raise

    def _open_rrd(self, rrd_path: Path, app_id: str, recording_id: str | None) -> None:
        import rerun as rr

        _open_for_writing(rrd_path, ".rrd recording").close()  # a clear error before rerun tries
        if recording_id is None:
            seed = _canonical_json(self.metadata, "metadata") + "\n" + rrd_path.name
            recording_id = str(uuid.uuid5(uuid.NAMESPACE_URL, seed))
        self._rrd = rr.RecordingStream(app_id, recording_id=recording_id)
        self._rrd.save(str(rrd_path))
        self._rrd.send_recording_name(f"{self.metadata.get('stage', 'run')} {rrd_path.stem}")
        self._send_start_time(self.metadata.get("start_time"))
        self._rrd.send_property("run", rr.AnyValues(**self.metadata))

    # ------------------------------------------------------------------ plumbing

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _send_start_time(self, iso: str | None) -> None:
        try:
            when = datetime.fromisoformat(iso) if iso else None
        except ValueError:
            when = None
        if when is not None:
            self._rrd.send_recording_start_time_nanos(round(when.timestamp() * 1e6) * 1000)

    def _check_open(self) -> None:
        if self._closed:
            raise UserError("recorder: already closed; open a new Recorder to write more")

    def _topic(self, group: str) -> str:
        return f"/{self.source}/{group}"

    def _channel(self, topic: str, kind: str, schema: dict[str, Any], fields: tuple[str, ...], meta: dict[str, str]) -> _Channel:
        known = self._channels.get(topic)
        if known is not None:
            if known.fields != fields:
                raise UserError(
                    f"{topic}: series {list(fields)} differ from the ones first logged on this topic {list(known.fields)}"
                )
            return known
        from mcap.well_known import MessageEncoding, SchemaEncoding

        schema_id = self._mcap.register_schema(
            name=schema["title"], encoding=SchemaEncoding.JSONSchema, data=json.dumps(schema, separators=(",", ":")).encode()
        )
        channel_meta = {"kind": kind, "names": json.dumps(list(fields)), **meta}
        channel_id = self._mcap.register_channel(
            topic=topic, message_encoding=MessageEncoding.JSON, schema_id=schema_id, metadata=channel_meta
        )
        self._channels[topic] = _Channel(channel_id, fields)
        return self._channels[topic]

    def _write(self, channel: _Channel, log_ns: np.ndarray, messages: list[dict[str, Any]]) -> None:
        for ns, msg in zip(log_ns.tolist(), messages):
            self._mcap.add_message(
                channel_id=channel.id, log_time=ns, publish_time=ns, sequence=channel.sequence,
                data=json.dumps(msg, separators=(",", ":")).encode(),
            )
            channel.sequence += 1

    def _write_table(self, topic: str, kind: str, title: str, units: str, t: np.ndarray, ns: np.ndarray,
                     names: list[str], values: np.ndarray) -> None:
        """One message per sample: {"t": s, name: value, ...} (values (S, len(names)))."""
        if self._mcap is None:
            return
        fields = tuple(names)
        channel = self._channel(topic, kind, _number_schema(title, fields, units), fields, {"units": units})
        rows = values.tolist()
        messages = [{"t": tk, **dict(zip(fields, row))} for tk, row in zip(t.tolist(), rows)]
        self._write(channel, ns, messages)

    def _rrd_series(self, entity: str, names: list[str], ns: np.ndarray, values: np.ndarray, *, points: bool = False) -> None:
        """An N-wide scalar entity on the sim_time timeline, styled once (static) with the series names."""
        import rerun as rr

        if entity not in self._entities:
            style = (
                rr.SeriesPoints(names=names, markers=["square"] * len(names), marker_sizes=[3.0] * len(names))
                if points else rr.SeriesLines(names=names)
            )
            self._rrd.log(entity, style, static=True)
            self._entities[entity] = "raster" if points else "series"
        if len(ns) == 0:
            return
        self._rrd.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))],
            columns=rr.Scalars.columns(scalars=values.ravel()).partition(lengths=np.full(len(ns), values.shape[1])),
        )

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        """Another named str -> str record (MCAP metadata and rerun recording property)."""
        self._check_open()
        if not isinstance(name, str) or not _TOPIC_SEGMENT.match(name) or name == "run":
            raise UserError(f"recorder: metadata name must be a word other than 'run', got {name!r}")
        values = dict(values)
        for key, value in values.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise UserError(f"recorder: metadata {name!r} must map str to str; {key!r}: {value!r} does not")
        if self._mcap is not None:
            self._mcap.add_metadata(name, values)
        if self._rrd is not None:
            import rerun as rr

            self._rrd.send_property(name, rr.AnyValues(**values))

    # ------------------------------------------------------------------ what runs log

    def log_spikes(self, times_s: Any, neurons: Any, names: Sequence[str]) -> None:
        """Spike events: ``neurons[k]`` (an index into ``names``) fired in the step at ``times_s[k]``."""
        self._check_open()
        topic = self._topic("spikes")
        t, ns = _times(times_s, topic)
        names = _names(names, topic)
        idx = np.asarray(neurons)
        if idx.shape != t.shape:
            raise UserError(f"{topic}: {len(t)} spike times but neuron indices of shape {idx.shape}")
        if len(idx) and (not np.issubdtype(idx.dtype, np.integer) or idx.min() < 0 or idx.max() >= len(names)):
            raise UserError(f"{topic}: neuron indices must be integers in 0..{len(names) - 1} (one per name)")
        idx = idx.astype(np.int64)
        if self._mcap is not None:
            channel = self._channel(topic, "spikes", SPIKE_SCHEMA, tuple(names), {"units": "s"})
            self._write(channel, ns, [{"t": tk, "neuron": i, "label": names[i]} for tk, i in zip(t.tolist(), idx.tolist())])
        if self._rrd is not None:
            # raster: one row per spiking step, the neuron's own index where it fired, NaN elsewhere
            steps, inverse = np.unique(ns, return_inverse=True)
            raster = np.full((len(steps), len(names)), np.nan)
            raster[inverse, idx] = idx
            self._rrd_series(topic[1:], names, steps, raster, points=True)

    def log_traces(self, t_s: Any, v: Any, g: Any, names: Sequence[str]) -> None:
        """Membrane potential ``v`` and adaptation ``g``, both (samples, neurons), of the named neurons."""
        self._check_open()
        what = self._topic("neurons")
        t, ns = _times(t_s, what)
        names = _names(names, what)
        shape = (len(t), len(names))
        v = _finite_array(v, shape, f"{what}/v")
        g = _finite_array(g, shape, f"{what}/g")
        for var, values, title in (("v", v, "cpg.MembranePotential"), ("g", g, "cpg.Adaptation")):
            topic = f"{what}/{var}"
            self._write_table(topic, f"neuron_{var}", title, "model units (no physical unit)", t, ns, names, values)
            if self._rrd is not None:
                self._rrd_series(topic[1:], names, ns, values)

    def log_joint_angles(self, t_s: Any, angles: Mapping[str, Any]) -> None:
        """Joint angles in degrees, RedBot conventions (hip + forward, knee 180 = straight)."""
        self._log_named_series("joints", "joints", "cpg.JointAngles", "deg", t_s, angles)

    def log_scalars(self, t_s: Any, topic: str, series: Mapping[str, Any], *, units: str = "") -> None:
        """Any other named series, e.g. ``log_scalars(t, "/sim/filter", {"left_hip_raw": x})``.

        ``topic`` is a path below the source ("filter" or "/sim/filter"); the groups the
        other log_* methods own (`RESERVED_GROUPS`) are refused. ``units`` is stored in
        the channel metadata.
        """
        group = self._scalar_group(topic)
        self._log_named_series(group, "scalars", "cpg.Scalars", str(units), t_s, series)

    def _scalar_group(self, topic: str) -> str:
        if not isinstance(topic, str):
            raise UserError(f"log_scalars: topic must be a string, got {topic!r}")
        parts = topic.strip("/").split("/")
        if topic.startswith("/"):
            if parts[0] != self.source:
                raise UserError(f"log_scalars: topic {topic!r} must start with /{self.source}/ (the recorder's source)")
            parts = parts[1:]
        if not parts or not all(_TOPIC_SEGMENT.match(p) for p in parts):
            raise UserError(f"log_scalars: topic {topic!r} must be words (letters, digits, _) separated by /")
        if parts[0] in RESERVED_GROUPS:
            raise UserError(f"log_scalars: /{self.source}/{parts[0]} is written by log_{parts[0]}-style methods; pick another topic")
        return "/".join(parts)

    def _log_named_series(self, group: str, kind: str, title: str, units: str, t_s: Any, series: Mapping[str, Any]) -> None:
        self._check_open()
        topic = self._topic(group)
        t, ns = _times(t_s, topic)
        if not isinstance(series, Mapping):
            raise UserError(f"{topic}: expected a mapping of series name -> array, got {type(series).__name__}")
        names = _names(series.keys(), topic)
        columns = []
        for name in names:
            col = np.asarray(series[name], dtype=np.float64)
            if col.shape != t.shape:
                raise UserError(f"{topic}: series {name!r} has shape {col.shape}, times have {t.shape}")
            columns.append(col)
        values = _finite_array(np.stack(columns, axis=1), (len(t), len(names)), topic)
        self._write_table(topic, kind, title, units, t, ns, names, values)
        if self._rrd is not None:
            self._rrd_series(topic[1:], names, ns, values)

    def log_stick_figure(self, t_s: Any, legs: Mapping[str, Any]) -> None:
        """Leg poses: per leg an (S, 3, 2) array of hip, knee, foot (x forward, y up) in m.

        MCAP: one message per sample with flat fields ``<leg>_<point>_<x|y>``. rerun: one
        LineStrips2D entity per leg; rerun's 2-D views draw +y downwards, so the .rrd stores
        (x, -y) to show the robot upright.
        """
        self._check_open()
        topic = self._topic("robot/legs")
        t, ns = _times(t_s, topic)
        if not isinstance(legs, Mapping) or not legs:
            raise UserError(f"{topic}: expected a mapping of leg ('left'/'right') -> (S, 3, 2) array")
        unknown = [leg for leg in legs if leg not in LEGS]
        if unknown:
            raise UserError(f"{topic}: unknown leg(s) {', '.join(map(repr, unknown))}; legs are {', '.join(LEGS)}")
        poses = {leg: _finite_array(legs[leg], (len(t), 3, 2), f"{topic} {leg}") for leg in LEGS if leg in legs}
        names = [f"{leg}_{point}_{axis}" for leg in poses for point in LEG_POINTS for axis in "xy"]
        flat = np.concatenate([poses[leg].reshape(len(t), 6) for leg in poses], axis=1)
        self._write_table(topic, "legs", "cpg.LegPoses", "m", t, ns, names, flat)
        if self._rrd is not None:
            import rerun as rr

            for leg, pts in poses.items():
                entity = f"{self.source}/robot/{leg}"
                if entity not in self._entities:
                    self._rrd.log(entity, rr.LineStrips2D.from_fields(colors=[_LEG_COLORS[leg]], radii=[0.004]), static=True)
                    self._entities[entity] = "robot"
                if len(ns):
                    shown = pts * np.array([1.0, -1.0])
                    self._rrd.send_columns(
                        entity,
                        indexes=[rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))],
                        columns=rr.LineStrips2D.columns(strips=list(shown)).partition(lengths=np.ones(len(ns), dtype=np.int64)),
                    )

    # ------------------------------------------------------------------ finishing

    def _blueprint(self):
        import rerun.blueprint as rrb

        titles = {"spikes": "Spike raster (neuron index)", "neurons/v": "Membrane potential v",
                  "neurons/g": "Adaptation g", "joints": "Joint angles (deg)"}
        series = []
        robot = False
        for entity, kind in self._entities.items():
            group = entity.split("/", 1)[1]
            if kind == "robot":
                robot = True
                continue
            legend = rrb.PlotLegend(visible=False) if kind == "raster" else None
            series.append(rrb.TimeSeriesView(origin=f"/{entity}", name=titles.get(group, group), plot_legend=legend))
        if not series and not robot:
            return None
        if not robot:
            return rrb.Blueprint(rrb.Vertical(*series), collapse_panels=True)
        figure = rrb.Spatial2DView(origin=f"/{self.source}/robot", name="Stick figure (sagittal plane)")
        if not series:
            return rrb.Blueprint(figure, collapse_panels=True)
        return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*series), figure, column_shares=[3, 2]), collapse_panels=True)

    def close(self) -> None:
        """Finish both files (idempotent); the MCAP summary and the rerun blueprint are written here."""
        if self._closed:
            return
        self._closed = True
        if self._mcap is not None:
            self._mcap.finish()
            self._mcap_file.close()
        if self._rrd is not None:
            blueprint = self._blueprint()
            if blueprint is not None:
                self._rrd.send_blueprint(blueprint, make_active=True, make_default=True)
            self._rrd.flush()
            self._rrd.disconnect()


def record_simulation(
    result: Any,
    net: Any,
    mcap_path: str | Path | None = None,
    rrd_path: str | Path | None = None,
    *,
    stage: str = "simulate",
    metadata: Mapping[str, str] | None = None,
    member: int = 0,
) -> None:
    """Write one member of a `SimResult` (spikes, and v/g when it has traces) to both files.

    Step k is at t = k*h. Only the steps the member actually ran are written (an early
    stop leaves the rest of the raster empty, not silent). ``net`` supplies the neuron
    names and h; its name, order and integrator go into a "network" metadata record.
    """
    n_members, _, n = result.raster.shape
    if not (0 <= member < n_members):
        raise UserError(f"record_simulation: member {member} is outside 0..{n_members - 1}")
    if len(net.names) != n:
        raise UserError(f"record_simulation: network {net.name!r} has {len(net.names)} neurons, the result {n}")
    if result.h != net.h:
        raise UserError(f"record_simulation: result step {result.h!r} s differs from network {net.name!r} h = {net.h!r} s")
    steps = int(result.steps_run[member])
    t = np.arange(steps) * result.h
    spike_steps, spike_neurons = np.nonzero(result.raster[member, :steps])
    meta = run_metadata(stage) if metadata is None else metadata
    with Recorder(mcap_path, rrd_path, metadata=meta) as rec:
        rec.add_metadata("network", {
            "name": net.name, "h": repr(float(net.h)), "order": net.order, "integrator": net.integrator,
            "member": str(member), "neurons": json.dumps(net.names),
        })
        rec.log_spikes(t[spike_steps], spike_neurons, net.names)
        if result.v is not None:
            rec.log_traces(t, result.v[member, :steps], result.g[member, :steps], net.names)


# --------------------------------------------------------------------------- reading back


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
    other_metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    spikes: Spikes | None = None
    traces: Traces | None = None
    joints: Series | None = None
    legs: dict[str, np.ndarray] | None = None  # leg -> (S, 3, 2) hip, knee, foot xy, m
    legs_t: np.ndarray | None = None
    scalars: dict[str, Series] = field(default_factory=dict)  # topic -> series
    log_times: dict[str, np.ndarray] = field(default_factory=dict)  # topic -> int64 ns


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
                messages.setdefault(channel.topic, []).append(json.loads(message.data))
                log_times.setdefault(channel.topic, []).append(message.log_time)
            summary = reader.get_summary()
        except (McapError, ValueError, OSError, EOFError) as exc:
            raise UserError(f"{path}: not a readable MCAP recording ({exc})") from None
    if summary is not None:
        for channel in summary.channels.values():
            channels.setdefault(channel.topic, channel)
    if "run" not in records:
        raise UserError(f"{path}: no 'run' metadata record; was it written by cpg.record?")
    meta = records.pop("run")
    out = Recording(path=str(path), metadata=meta, source=meta.get("source", "sim"), other_metadata=records)
    out.log_times = {topic: np.asarray(ns, dtype=np.int64) for topic, ns in log_times.items()}
    for topic, channel in channels.items():
        kind = channel.metadata.get("kind")
        names = json.loads(channel.metadata.get("names", "[]"))
        rows = messages.get(topic, [])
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
    return out


__all__: Sequence[str] = (
    "Recorder",
    "Recording",
    "Spikes",
    "Traces",
    "Series",
    "record_simulation",
    "read_mcap",
    "run_metadata",
    "config_hash",
    "start_time",
)
