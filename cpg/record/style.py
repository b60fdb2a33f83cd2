"""How recordings look: one colour per series, leg colours, the v axis range, stick-figure bounds."""

from __future__ import annotations

import colorsys

import numpy as np

#: matplotlib's tab10: the first ten series get the colours of the report's figures.
_TAB10 = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
          (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
LEG_COLORS = {"left": (31, 119, 180), "right": (214, 39, 40)}
GROUND_COLOR = (110, 110, 110)
#: (source, role) -> colour of a joint's series: plans in greys and blues, bodies in warm colours.
JOINT_COLORS = {("sim", "commanded"): (127, 127, 127), ("firmware", "commanded"): (31, 119, 180),
                ("physics", "commanded"): (44, 160, 44), ("hardware", "commanded"): (255, 127, 14),
                ("sim", "measured"): (148, 103, 189), ("firmware", "measured"): (23, 190, 207),
                ("physics", "measured"): (140, 86, 75), ("hardware", "measured"): (214, 39, 40)}
#: The v axis reaches down to -V_DEPTH times the largest |v| (about the threshold); deeper is clipped and noted.
V_DEPTH = 20.0


def series_colors(n: int) -> list[tuple[int, int, int]]:
    """``n`` distinct RGB colours: tab10, then hues spaced by the golden angle."""
    colors = list(_TAB10[:n])
    for k in range(len(colors), n):
        r, g, b = colorsys.hsv_to_rgb((k * 0.618033988749895) % 1.0, 0.75, 0.85)
        colors.append((round(255 * r), round(255 * g), round(255 * b)))
    return colors


class RangeTracker:
    """Extremes of the membrane potentials logged in batches, and a y range that keeps the spiking visible.

    An integrate-and-fire neuron's interesting part lies between its reset and its
    threshold (about the largest v); strong inhibition drives v far below (table07's
    half-centre to -895, large weights to -1e5) and would flatten it. The range is the
    data's own when the lowest v is within `V_DEPTH` times the top's magnitude of zero;
    otherwise it is clipped there and the excursions are named (minimum, share below).
    """

    def __init__(self) -> None:
        self.min = self.max = None
        self.sample: list[np.ndarray] = []  # every k-th value, for the share below the clip

    def add(self, values: np.ndarray) -> None:
        if values.size == 0:
            return
        vmin, vmax = float(values.min()), float(values.max())
        self.min = vmin if self.min is None else min(self.min, vmin)
        self.max = vmax if self.max is None else max(self.max, vmax)
        flat = values.ravel()
        self.sample.append(flat[:: max(1, flat.size // 20_000)])

    def axis(self) -> tuple[tuple[float, float], str] | None:
        """((lo, hi), note): the y range, and what lies outside it ("" when nothing is clipped)."""
        if self.min is None:
            return None
        scale = max(abs(self.max), 1e-9)
        floor = -V_DEPTH * scale
        if self.min >= floor:
            pad = 0.05 * max(self.max - self.min, 1e-9)
            return (self.min - pad, self.max + pad), ""
        pad = 0.05 * (self.max - floor)
        below = float(np.mean(np.concatenate(self.sample) < floor))
        return (floor - pad, self.max + pad), (f"clipped at {floor:.3g}: {100 * below:.0f} % of samples lie below, "
                                               f"down to {self.min:.4g}")


class BoundsTracker:
    """Extent of every stick-figure point logged (x forward, y up), for fixed view bounds."""

    def __init__(self) -> None:
        self.box: list[float] | None = None  # x0, x1, y0, y1

    def add(self, points: np.ndarray) -> None:
        if points.size == 0:
            return
        x, y = points[..., 0], points[..., 1]
        box = [float(x.min()), float(x.max()), float(min(y.min(), 0.0)), float(y.max())]  # the ground (y = 0) in view
        if self.box is None:
            self.box = box
        else:
            self.box = [min(self.box[0], box[0]), max(self.box[1], box[1]), min(self.box[2], box[2]), max(self.box[3], box[3])]

    def bounds(self, margin: float = 0.15) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """((x0, x1), (y0, y1)) with ``margin`` of the larger side around the figure."""
        if self.box is None:
            return None
        x0, x1, y0, y1 = self.box
        pad = margin * max(x1 - x0, y1 - y0, 1e-3)
        return (x0 - pad, x1 + pad), (y0 - pad, y1 + pad)
