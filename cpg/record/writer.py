"""`Recorder`: one run, simulated or on hardware, fanned out to an MCAP file and a rerun .rrd.

Every series goes to both files under the same name: MCAP topic ``/<source>/<group>``
and rerun entity ``<source>/<group>``; joint angles also go to the standard
``/joints/<role>`` (foxglove.JointStates) and ``/transforms`` (foxglove.FrameTransforms)
topics, the same in every recording, and to one rerun entity per joint,
``<source>/joints/<role>/<joint>``. Times are seconds since the run start (MCAP log
times add the start time, see `mcap_sink`). Arguments are checked before anything is
written, so a bad call leaves both files as they were. Both files are written under
temporary names and renamed on `close`; an exception (Ctrl-C included) inside the
``with`` block deletes them instead, so no half recording is ever left under its name.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from cpg.errors import UserError
from cpg.robot.servos import ADC_MAX

from . import checks, standard
from .joint_states import DEFAULT_ROLE, ROLES, TRANSFORMS_TOPIC, joint_states_topic, link_frames
from .mcap_sink import McapSink
from .metadata import SOURCES, check_source, run_metadata, start_ns
from .rrd_sink import RrdSink
from .style import LEG_COLORS

LEGS = ("left", "right")
LEG_POINTS = ("hip", "knee", "foot")
#: Topic groups written by the dedicated log_* methods; log_scalars may not reuse them.
RESERVED_GROUPS = ("spikes", "neurons", "joints", "robot")


class Recorder:
    """Writes one run to an MCAP file and/or a rerun .rrd file; use as a context manager.

    ``metadata`` (from `run_metadata`) becomes the MCAP metadata record "run" and the rerun
    recording property "run"; its "source", if present, must agree with ``source`` (one of
    `SOURCES`). Every log_* call may be repeated (e.g. per hardware tick batch); later
    calls on the same topic must use the same series names. ``recording_id`` defaults to
    a UUID derived from the metadata and the .rrd file name, so re-running a stage reuses
    the id while two recordings of one stage stay distinct in the viewer; give two
    recorders the same ``recording_id`` (a plan and its robot run) to overlay them in one
    rerun recording. ``geometry`` (`cpg.robot.Geometry`) sets the link frames' lengths.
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
        geometry: Any = None,
    ) -> None:
        check_source(source, "recorder: source")
        if mcap_path is None and rrd_path is None:
            raise UserError("recorder: give an mcap_path, an rrd_path or both")
        meta = dict(run_metadata("unspecified", source=source) if metadata is None else metadata)
        for key, value in meta.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise UserError(f"recorder: metadata must map str to str; {key!r}: {value!r} does not")
        if meta.setdefault("source", source) != source:
            raise UserError(f"recorder: metadata says source {meta['source']!r} but the recorder writes {source!r}")
        self.source = source
        self.geometry = geometry  # cpg.robot.Geometry of the link frames (None: the RedBot's)
        self.metadata = meta
        self.start_ns = start_ns(meta)
        self._fields: dict[str, tuple[str, ...]] = {}
        self._last_t: dict[str, float] = {}  # standard topic -> the last time logged on it
        self._closed = False
        self._mcap: McapSink | None = None
        self._rrd: RrdSink | None = None
        if mcap_path is not None:
            self._mcap = McapSink(mcap_path, meta, self.start_ns)
        if rrd_path is not None:
            try:
                self._rrd = RrdSink(rrd_path, meta, source, app_id, recording_id)
            except BaseException:
                if self._mcap is not None:
                    self._mcap.discard()
                raise

    # ------------------------------------------------------------------ plumbing

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, exc_type, *exc: Any) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def _check_open(self) -> None:
        if self._closed:
            raise UserError("recorder: already closed; open a new Recorder to write more")

    def _topic(self, group: str) -> str:
        return f"/{self.source}/{group}"

    def _claim(self, topic: str, fields: Sequence[str]) -> None:
        """The series names of a topic are fixed by its first call."""
        fields = tuple(fields)
        known = self._fields.setdefault(topic, fields)
        if known != fields:
            raise UserError(f"{topic}: series {list(fields)} differ from the ones first logged on this topic {list(known)}")

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        """Another named str -> str record (MCAP metadata and rerun recording property)."""
        self._check_open()
        if not isinstance(name, str) or not checks.TOPIC_SEGMENT.match(name) or name == "run":
            raise UserError(f"recorder: metadata name must be a word other than 'run', got {name!r}")
        values = dict(values)
        for key, value in values.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise UserError(f"recorder: metadata {name!r} must map str to str; {key!r}: {value!r} does not")
        if self._mcap is not None:
            self._mcap.add_metadata(name, values)
        if self._rrd is not None:
            self._rrd.property(name, values)

    # ------------------------------------------------------------------ what runs log

    def log_spikes(self, times_s: Any, neurons: Any, names: Sequence[str]) -> None:
        """Spike events: ``neurons[k]`` (an index into ``names``) fired in the step at ``times_s[k]``."""
        self._check_open()
        topic = self._topic("spikes")
        t, ns = checks.times(times_s, topic)
        names = checks.series_names(names, topic)
        idx = np.asarray(neurons)
        if idx.shape != t.shape:
            raise UserError(f"{topic}: {len(t)} spike times but neuron indices of shape {idx.shape}")
        if len(idx) and (not np.issubdtype(idx.dtype, np.integer) or idx.min() < 0 or idx.max() >= len(names)):
            raise UserError(f"{topic}: neuron indices must be integers in 0..{len(names) - 1} (one per name)")
        idx = idx.astype(np.int64)
        self._claim(topic, names)
        if self._mcap is not None:
            self._mcap.spikes(topic, t, ns, idx, names)
        if self._rrd is not None:
            # raster: one row per spiking step, the neuron's own index where it fired, NaN elsewhere
            steps, inverse = np.unique(ns, return_inverse=True)
            raster = np.full((len(steps), len(names)), np.nan)
            raster[inverse, idx] = idx
            self._rrd.series(topic[1:], names, steps, raster, points=True)

    def log_traces(self, t_s: Any, v: Any, g: Any, names: Sequence[str]) -> None:
        """Membrane potential ``v`` and adaptation ``g``, both (samples, neurons), of the named neurons."""
        self._check_open()
        what = self._topic("neurons")
        t, ns = checks.times(t_s, what)
        names = checks.series_names(names, what)
        shape = (len(t), len(names))
        v = checks.finite_array(v, shape, f"{what}/v")
        g = checks.finite_array(g, shape, f"{what}/g")
        self._claim(f"{what}/v", names)
        self._claim(f"{what}/g", names)
        for var, values, title in (("v", v, "cpg.MembranePotential"), ("g", g, "cpg.Adaptation")):
            topic = f"{what}/{var}"
            if self._mcap is not None:
                self._mcap.table(topic, f"neuron_{var}", title, "model units (no physical unit)", t, ns, names, values)
            if self._rrd is not None:
                self._rrd.series(topic[1:], names, ns, values, track_range=var == "v")

    def log_joint_angles(self, t_s: Any, angles: Mapping[str, Any], *, velocity_deg_s: Mapping[str, Any] | None = None,
                         effort_nm: Mapping[str, Any] | None = None) -> None:
        """The source's own joint angles in degrees, RedBot conventions (hip + forward, knee 180 = straight).

        A plan (sim, firmware) commands them, a body (physics, hardware) measures them
        (`DEFAULT_ROLE`). Written three ways: the human-readable ``/<src>/joints`` (deg),
        ``/joints/<role>`` as foxglove.JointStates (rad, rad/s, N m) and, with a leg's hip
        and knee, the link frames on ``/transforms`` (foxglove.FrameTransforms).
        """
        self.log_joint_states(t_s, DEFAULT_ROLE[self.source], angles, velocity_deg_s=velocity_deg_s, effort_nm=effort_nm)

    def log_joint_states(self, t_s: Any, role: str, angles: Mapping[str, Any], *,
                         velocity_deg_s: Mapping[str, Any] | None = None, effort_nm: Mapping[str, Any] | None = None) -> None:
        """Joint angles (deg) of one role, "commanded" or "measured", as foxglove.JointStates on ``/joints/<role>``.

        Velocities (deg/s) and efforts (N m), when given, must name the same joints. The
        role the source owns (`DEFAULT_ROLE`) also writes ``/<src>/joints`` and the link
        frames; the other role only its JointStates (and its rerun series).
        """
        self._check_open()
        if role not in ROLES:
            raise UserError(f"log_joint_states: role must be one of {', '.join(ROLES)}, got {role!r}")
        topic = joint_states_topic(role)
        t, ns = checks.times(t_s, topic)
        names, position = self._series_table(topic, t, angles)
        extra = {}
        for what, given in (("velocity_deg_s", velocity_deg_s), ("effort_nm", effort_nm)):
            if given is None:
                continue
            if not isinstance(given, Mapping) or list(given.keys()) != names:
                got = list(given.keys()) if isinstance(given, Mapping) else type(given).__name__
                raise UserError(f"{topic}: {what} must name the joints of the angles {names} in order, got {got}")
            extra[what] = self._series_table(f"{topic} {what}", t, given)[1]
        primary = role == DEFAULT_ROLE[self.source]
        if primary:
            self._claim(self._topic("joints"), names)
        self._claim(topic, names)
        if self._mcap is not None:
            if primary:
                self._mcap.table(self._topic("joints"), "joints", "cpg.JointAngles", "deg", t, ns, names, position)
            velocity = extra.get("velocity_deg_s")
            self._mcap.joint_states(topic, role, ns, names, np.radians(position),
                                    None if velocity is None else np.radians(velocity), extra.get("effort_nm"))
            if primary:
                frames = link_frames(dict(zip(names, position.T)), self.geometry)
                if frames:
                    self._mcap.frame_transforms(TRANSFORMS_TOPIC, ns, frames)
        if self._rrd is not None:
            self._rrd.joint_series(role, names, ns, position)

    def log_sensors(self, t_s: Any, *, switches: Mapping[str, Any] | None = None, adc_counts: Mapping[str, Any] | None = None,
                    angles_deg: Mapping[str, Any] | None = None) -> None:
        """The robot's sensors (table03) on the standard topics, the same for every body (`standard.SENSORS`).

        ``switches``: table03's four switches (`standard.SWITCHES`, in that order), 0 open /
        1 closed -> ``/sensors/switches``; ``adc_counts``: the potentiometers' ADC counts per
        joint (`cpg.robot.JOINTS` order, whole numbers 0 .. ADC_MAX) -> ``/sensors/adc``;
        ``angles_deg``: the angles the controller decodes from them (deg) -> ``/sensors/angles``.
        Give any of the three (at least one); every array has one value per time.
        """
        self._check_open()
        given = {"switches": switches, "adc_counts": adc_counts, "angles_deg": angles_deg}
        if all(v is None for v in given.values()):
            raise UserError("log_sensors: give switches, adc_counts or angles_deg")
        t, ns = checks.times(t_s, "/sensors")
        tables = {}
        for what, series in given.items():
            if series is None:
                continue
            topic, _, _, _, value_type = standard.SENSORS[what]
            fields = standard.SENSOR_FIELDS[what]
            if not isinstance(series, Mapping) or tuple(series.keys()) != fields:
                got = list(series.keys()) if isinstance(series, Mapping) else type(series).__name__
                raise UserError(f"{topic}: {what} must name {list(fields)} in this order, got {got}")
            names, values = self._series_table(topic, t, series)
            if what == "switches" and np.any((values != 0) & (values != 1)):
                raise UserError(f"{topic}: switches must be 0 (open) or 1 (closed), got {float(values[(values != 0) & (values != 1)][0])!r}")
            if what == "adc_counts" and np.any((values != np.rint(values)) | (values < 0) | (values > ADC_MAX)):
                bad = float(values[(values != np.rint(values)) | (values < 0) | (values > ADC_MAX)][0])
                raise UserError(f"{topic}: ADC counts must be whole numbers 0 .. {ADC_MAX}, got {bad:g}")
            tables[what] = (topic, names, values, value_type)
        for topic, names, _, _ in tables.values():
            self._check_claim(topic, names)
            self._check_after_last(topic, t)
        for what, (topic, names, values, value_type) in tables.items():
            self._claim(topic, names)
            _, title, kind, units, _ = standard.SENSORS[what]
            self._write_standard(topic, kind, title, units, value_type, t, ns, names, values)

    def log_contacts(self, t_s: Any, normal_n: Mapping[str, Any], tangential_n: Mapping[str, Any]) -> None:
        """Per foot (leg "left"/"right"), the normal and tangential contact force in N -> ``/contacts``.

        The same topic, schema (``cpg.FootContacts``) and fields (``<leg>_normal``,
        ``<leg>_tangential``) for every source that knows the forces.
        """
        self._check_open()
        topic, title, kind, units, value_type = standard.CONTACTS
        t, ns = checks.times(t_s, topic)
        for what, given in (("normal_n", normal_n), ("tangential_n", tangential_n)):
            if not isinstance(given, Mapping) or not given or any(leg not in LEGS for leg in given):
                got = list(given.keys()) if isinstance(given, Mapping) else type(given).__name__
                raise UserError(f"{topic}: {what} must map legs ({', '.join(LEGS)}) to forces, got {got}")
        if list(normal_n.keys()) != list(tangential_n.keys()):
            raise UserError(f"{topic}: normal_n names legs {list(normal_n)}, tangential_n {list(tangential_n)}; give the same")
        series = {}
        for leg in normal_n:
            series[f"{leg}_normal"] = normal_n[leg]
            series[f"{leg}_tangential"] = tangential_n[leg]
        names, values = self._series_table(topic, t, series)
        self._check_claim(topic, names)
        self._check_after_last(topic, t)
        self._claim(topic, names)
        self._write_standard(topic, kind, title, units, value_type, t, ns, names, values)

    def _check_claim(self, topic: str, names: Sequence[str]) -> None:
        known = self._fields.get(topic)
        if known is not None and known != tuple(names):
            raise UserError(f"{topic}: series {list(names)} differ from the ones first logged on this topic {list(known)}")

    def _check_after_last(self, topic: str, t: np.ndarray) -> None:
        """One message per sample on a standard topic: a later call continues after the last time logged (a second
        writer of the same samples, e.g. a run's own sensor model and a closed loop's readings, is refused)."""
        last = self._last_t.get(topic)
        if last is not None and len(t) and t[0] <= last:
            raise UserError(f"{topic}: times start at {float(t[0])!r} s, not after the {last!r} s already logged on this topic "
                            "(one message per sample: log each sample once)")

    def _write_standard(self, topic, kind, title, units, value_type, t, ns, names, values) -> None:
        if len(t):
            self._last_t[topic] = float(t[-1])
        if self._mcap is not None:
            self._mcap.table(topic, kind, title, units, t, ns, names, values, value_type)
        if self._rrd is not None:
            self._rrd.series(standard.rerun_entity(self.source, topic), names, ns, values)

    def log_scalars(self, t_s: Any, topic: str, series: Mapping[str, Any], *, units: str = "") -> None:
        """Any other named series, e.g. ``log_scalars(t, "/sim/filter", {"left_hip_raw": x})``.

        ``topic`` is a path below the source ("filter" or "/sim/filter"); the groups the
        other log_* methods own (`RESERVED_GROUPS`) are refused. ``units`` is stored in
        the channel metadata.
        """
        group = self._scalar_group(topic)
        # one schema name per message body: the topic's own (cpg.scalars.adc, cpg.scalars.physics_body, ...)
        self._log_named_series(group, "scalars", f"cpg.scalars.{group.replace('/', '.')}", str(units), t_s, series)

    def _scalar_group(self, topic: str) -> str:
        if not isinstance(topic, str):
            raise UserError(f"log_scalars: topic must be a string, got {topic!r}")
        parts = topic.strip("/").split("/")
        if topic.startswith("/"):
            if parts[0] != self.source:
                raise UserError(f"log_scalars: topic {topic!r} must start with /{self.source}/ (the recorder's source)")
            parts = parts[1:]
        if not parts or not all(checks.TOPIC_SEGMENT.match(p) for p in parts):
            raise UserError(f"log_scalars: topic {topic!r} must be words (letters, digits, _) separated by /")
        if parts[0] in RESERVED_GROUPS:
            raise UserError(f"log_scalars: /{self.source}/{parts[0]} is written by log_{parts[0]}-style methods; pick another topic")
        return "/".join(parts)

    @staticmethod
    def _series_table(topic: str, t: np.ndarray, series: Mapping[str, Any]) -> tuple[list[str], np.ndarray]:
        """(names, values (S, len(names))) of a mapping of series name -> array, checked against the times."""
        if not isinstance(series, Mapping):
            raise UserError(f"{topic}: expected a mapping of series name -> array, got {type(series).__name__}")
        names = checks.series_names(series.keys(), topic)
        columns = []
        for name in names:
            col = np.asarray(series[name], dtype=np.float64)
            if col.shape != t.shape:
                raise UserError(f"{topic}: series {name!r} has shape {col.shape}, times have {t.shape}")
            columns.append(col)
        return names, checks.finite_array(np.stack(columns, axis=1), (len(t), len(names)), topic)

    def _log_named_series(self, group: str, kind: str, title: str, units: str, t_s: Any, series: Mapping[str, Any]) -> None:
        self._check_open()
        topic = self._topic(group)
        t, ns = checks.times(t_s, topic)
        names, values = self._series_table(topic, t, series)
        self._claim(topic, names)
        if self._mcap is not None:
            self._mcap.table(topic, kind, title, units, t, ns, names, values)
        if self._rrd is not None:
            self._rrd.series(topic[1:], names, ns, values)

    def log_stick_figure(self, t_s: Any, legs: Mapping[str, Any]) -> None:
        """Leg poses: per leg an (S, 3, 2) array of hip, knee, foot (x forward, y up) in m.

        MCAP: ``/<src>/robot/legs``, one message per sample with flat fields
        ``<leg>_<point>_<x|y>`` (plottable), and ``/<src>/robot/scene``, the same poses as
        foxglove.SceneUpdate line strips with a ground line (drawable in Foxglove's 3D
        panel). rerun: one LineStrips2D entity per leg, a static ground line, fixed bounds.
        """
        self._check_open()
        topic = self._topic("robot/legs")
        t, ns = checks.times(t_s, topic)
        if not isinstance(legs, Mapping) or not legs:
            raise UserError(f"{topic}: expected a mapping of leg ('left'/'right') -> (S, 3, 2) array")
        unknown = [leg for leg in legs if leg not in LEGS]
        if unknown:
            raise UserError(f"{topic}: unknown leg(s) {', '.join(map(repr, unknown))}; legs are {', '.join(LEGS)}")
        poses = {leg: checks.finite_array(legs[leg], (len(t), 3, 2), f"{topic} {leg}") for leg in LEGS if leg in legs}
        names = [f"{leg}_{point}_{axis}" for leg in poses for point in LEG_POINTS for axis in "xy"]
        self._claim(topic, names)
        if self._mcap is not None:
            flat = np.concatenate([poses[leg].reshape(len(t), 6) for leg in poses], axis=1)
            self._mcap.table(topic, "legs", "cpg.LegPoses", "m", t, ns, names, flat)
            xs = np.concatenate([p[..., 0].ravel() for p in poses.values()])
            ground = (float(xs.min()) - 0.1, float(xs.max()) + 0.1) if xs.size else (-0.1, 0.1)
            self._mcap.scene(self._topic("robot/scene"), ns, poses, LEG_COLORS, ground)
        if self._rrd is not None:
            self._rrd.stick_figure(ns, poses)

    # ------------------------------------------------------------------ finishing

    def close(self) -> None:
        """Finish both files (idempotent) and rename them into place: summary, blueprint, ground line."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._mcap is not None:
                self._mcap.finish()
            if self._rrd is not None:
                self._rrd.finish()
        except BaseException:
            self._discard()
            raise

    def abort(self) -> None:
        """Stop without keeping anything: the temporary files are deleted, the targets untouched."""
        if self._closed:
            return
        self._closed = True
        self._discard()

    def _discard(self) -> None:
        for sink in (self._mcap, self._rrd):
            if sink is not None:
                try:
                    sink.discard()
                except Exception:  # noqa: BLE001 - discarding must not hide the original error
                    pass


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


__all__ = ["Recorder", "record_simulation", "LEGS", "LEG_POINTS", "RESERVED_GROUPS", "SOURCES"]
