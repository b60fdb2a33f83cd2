"""The rerun viewer's default layout: time series on the left, the stick figure on the right.

Only what was logged is shown. Membrane-potential views get a y range that keeps the
approach to threshold visible (inhibition can drive v to -1e5 and would flatten it); what
lies below is named in the view's title (`style.RangeTracker`). The stick figure has fixed bounds
around every pose of the run and the ground line, so the legs are never cropped.
"""

from __future__ import annotations

from typing import Mapping

from .joint_states import ROLES
from .metadata import SOURCES

TITLES = {"spikes": "Spike raster (neuron index)", "neurons/v": "Membrane potential v",
          "neurons/g": "Adaptation g"}


def joint_view(joint: str):
    """One joint's angle from every source and role: a plan's commands over a run's measurements.

    The contents name every source, so two recordings with one recording id (plan.rrd and
    run.rrd of a robot run) draw into the same view, whichever file the viewer reads first.
    """
    import rerun.blueprint as rrb

    contents = [f"/{source}/joints/{role}/{joint}" for role in ROLES for source in SOURCES]
    return rrb.TimeSeriesView(origin="/", contents=contents, name=f"{joint} (deg): commanded and measured")


def default_blueprint(source: str, entities: Mapping[str, str], ranges: Mapping, bounds):
    import rerun.blueprint as rrb

    series = []
    robot = False
    joints: list[str] = []
    for entity, kind in entities.items():
        group = entity.split("/", 1)[1]
        if kind == "robot":
            robot = True
            continue
        if kind == "joint":
            joint = entity.rsplit("/", 1)[1]
            if joint not in joints:
                joints.append(joint)
                series.append(joint_view(joint))
            continue
        name = TITLES.get(group, group)
        axis = None
        tracked = ranges.get(entity)
        shown = tracked.axis() if tracked is not None else None
        if shown is not None:
            (lo, hi), note = shown
            axis = rrb.ScalarAxis(range=(lo, hi))
            name = f"{name} ({note})" if note else name
        legend = rrb.PlotLegend(visible=False) if kind == "raster" else None
        series.append(rrb.TimeSeriesView(origin=f"/{entity}", name=name, plot_legend=legend, axis_y=axis))
    if not series and not robot:
        return None
    if not robot:
        return rrb.Blueprint(rrb.Vertical(*series), collapse_panels=True)
    box = bounds.bounds()
    visual = None
    if box is not None:
        (x0, x1), (y0, y1) = box
        visual = rrb.VisualBounds2D(x_range=(x0, x1), y_range=(-y1, -y0))  # stored as (x, -y)
    figure = rrb.Spatial2DView(origin=f"/{source}/robot", name="Stick figure (sagittal plane, ground at y = 0)",
                               visual_bounds=visual)
    if not series:
        return rrb.Blueprint(figure, collapse_panels=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*series), figure, column_shares=[3, 2]), collapse_panels=True)
