"""The rerun half of a recording: columns on the ``sim_time`` duration timeline, styled per series.

Written through a temporary file that `close` renames into place once rerun has flushed
it. rerun's 2-D views draw +y downwards, so the stick figure is stored as (x, -y) to
stand upright; the ground line (y = 0) is a static strip beside the legs.
"""

from __future__ import annotations

import uuid
from datetime import datetime
from typing import Mapping, Sequence

import numpy as np

from .blueprint import default_blueprint
from .files import AtomicFile
from .metadata import canonical_json
from .style import GROUND_COLOR, JOINT_COLORS, LEG_COLORS, BoundsTracker, RangeTracker, series_colors

TIMELINE = "sim_time"


class RrdSink:
    def __init__(self, path, metadata: Mapping[str, str], source: str, app_id: str, recording_id: str | None) -> None:
        import rerun as rr

        self.source = source
        self._target = AtomicFile(path, ".rrd recording")
        self._target.touch()  # a clear error before rerun tries
        # a recording shared with other files (an explicit id): each file's properties under its own
        # name (run_hardware, run_sim), so merging them keeps both
        self._property_suffix = "" if recording_id is None else f"_{source}"
        if recording_id is None:
            seed = canonical_json(dict(metadata), "metadata") + "\n" + self._target.path.name
            recording_id = str(uuid.uuid5(uuid.NAMESPACE_URL, seed))
        # send_properties=False: no wall-clock start time of its own (ours is the run's, reproducible)
        self._rr = rr.RecordingStream(app_id, recording_id=recording_id, send_properties=False)
        self._rr.save(str(self._target.partial))
        self._rr.send_recording_name(f"{metadata.get('stage', 'run')} {self._target.path.stem}")
        iso = metadata.get("start_time")
        if iso:
            when = datetime.fromisoformat(iso)
            self._rr.send_recording_start_time_nanos(round(when.timestamp() * 1e6) * 1000)
        self._rr.send_property(f"run{self._property_suffix}", rr.AnyValues(**metadata))
        self.entities: dict[str, str] = {}  # entity path -> view kind ("series" | "raster" | "robot")
        self.ranges: dict[str, RangeTracker] = {}  # entity path -> values seen (v plots get a useful axis)
        self.bounds = BoundsTracker()

    def property(self, name: str, values: Mapping[str, str]) -> None:
        import rerun as rr

        self._rr.send_property(f"{name}{self._property_suffix}", rr.AnyValues(**dict(values)))

    def _time(self, ns: np.ndarray):
        import rerun as rr

        return [rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))]

    def series(self, entity: str, names: Sequence[str], ns: np.ndarray, values: np.ndarray, *,
               points: bool = False, track_range: bool = False) -> None:
        """An N-wide scalar entity, styled once (static): each series its own colour and name."""
        import rerun as rr

        if entity not in self.entities:
            colors = series_colors(len(names))
            style = (
                rr.SeriesPoints(names=names, colors=colors, markers=["square"] * len(names), marker_sizes=[3.0] * len(names))
                if points else rr.SeriesLines(names=names, colors=colors)
            )
            self._rr.log(entity, style, static=True)
            self.entities[entity] = "raster" if points else "series"
        if track_range:
            self.ranges.setdefault(entity, RangeTracker()).add(values)
        if len(ns) == 0:
            return
        self._rr.send_columns(
            entity,
            indexes=self._time(ns),
            columns=rr.Scalars.columns(scalars=values.ravel()).partition(lengths=np.full(len(ns), values.shape[1])),
        )

    def joint_series(self, role: str, names: Sequence[str], ns: np.ndarray, values_deg: np.ndarray) -> None:
        """One entity per joint, ``<src>/joints/<role>/<joint>`` (deg), so a view per joint can overlay sources and roles."""
        import rerun as rr

        for k, name in enumerate(names):
            entity = f"{self.source}/joints/{role}/{name}"
            if entity not in self.entities:
                self._rr.log(entity, rr.SeriesLines(names=[f"{self.source} {role}"], colors=[JOINT_COLORS[self.source, role]],
                                                    widths=[2.5 if role == "commanded" else 1.5]), static=True)
                self.entities[entity] = "joint"
            if len(ns):
                self._rr.send_columns(entity, indexes=self._time(ns), columns=rr.Scalars.columns(scalars=values_deg[:, k]))

    def stick_figure(self, ns: np.ndarray, poses: Mapping[str, np.ndarray]) -> None:
        import rerun as rr

        for leg, pts in poses.items():
            entity = f"{self.source}/robot/{leg}"
            if entity not in self.entities:
                self._rr.log(entity, rr.LineStrips2D.from_fields(colors=[LEG_COLORS[leg]], radii=[0.004]), static=True)
                self.entities[entity] = "robot"
            self.bounds.add(pts)
            if len(ns):
                shown = pts * np.array([1.0, -1.0])
                self._rr.send_columns(
                    entity, indexes=self._time(ns),
                    columns=rr.LineStrips2D.columns(strips=list(shown)).partition(lengths=np.ones(len(ns), dtype=np.int64)),
                )

    def _ground(self) -> None:
        import rerun as rr

        box = self.bounds.bounds()
        if box is None:
            return
        (x0, x1), _ = box
        self._rr.log(f"{self.source}/robot/ground",
                     rr.LineStrips2D([[(x0, 0.0), (x1, 0.0)]], colors=[GROUND_COLOR], radii=[0.002], labels=["ground"]),
                     static=True)

    def finish(self) -> None:
        self._ground()
        blueprint = default_blueprint(self.source, self.entities, self.ranges, self.bounds)
        if blueprint is not None:
            self._rr.send_blueprint(blueprint, make_active=True, make_default=True)
        self._rr.flush()
        self._rr.disconnect()
        self._target.commit()

    def discard(self) -> None:
        try:
            self._rr.disconnect()
        finally:
            self._target.discard()
