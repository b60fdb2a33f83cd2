"""How recordings look: one colour per series, leg colours, the v axis range, stick-figure bounds."""

from __future__ import annotations

import colorsys

import numpy as np

#: matplotlib's tab10: the first ten series get the colours of the report's figures.
_TAB10 = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
          (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
LEG_COLORS = {"left": (31, 119, 180), "right": (214, 39, 40)}
GROUND_COLOR = (110, 110, 110)
#: Share of the samples allowed outside the v axis range on either side (clipped, noted in the title).
V_CLIP_QUANTILE = 0.01


def series_colors(n: int) -> list[tuple[int, int, int]]:
    """``n`` distinct RGB colours: tab10, then hues spaced by the golden angle."""
    colors = list(_TAB10[:n])
    for k in range(len(colors), n):
        r, g, b = colorsys.hsv_to_rgb((k * 0.618033988749895) % 1.0, 0.75, 0.85)
        colors.append((round(255 * r), round(255 * g), round(255 * b)))
    return colors


class RangeTracker:
    """Running extremes and 1 %/99 % quantiles of values logged in batches (for an axis range)."""

    def __init__(self) -> None:
        self.lo = self.hi = self.min = self.max = None
        self.count = 0

    def add(self, values: np.ndarray) -> None:
        if values.size == 0:
            return
        lo, hi = np.quantile(values, [V_CLIP_QUANTILE, 1 - V_CLIP_QUANTILE])
        vmin, vmax = float(values.min()), float(values.max())
        if self.count == 0:
            self.lo, self.hi, self.min, self.max = float(lo), float(hi), vmin, vmax
        else:
            self.lo, self.hi = min(self.lo, float(lo)), max(self.hi, float(hi))
            self.min, self.max = min(self.min, vmin), max(self.max, vmax)
        self.count += values.size

    def axis(self) -> tuple[tuple[float, float], str] | None:
        """(range, note): the quantile range padded by 10 %, and what lies outside it ("" if nothing)."""
        if self.count == 0:
            return None
        pad = 0.1 * max(self.hi - self.lo, 1e-9)
        lo, hi = self.lo - pad, self.hi + pad
        outside = []
        if self.min < lo:
            outside.append(f"min {self.min:.4g}")
        if self.max > hi:
            outside.append(f"max {self.max:.4g}")
        if not outside:
            return (self.min - pad, self.max + pad), ""
        return (lo, hi), f"axis {lo:.3g} .. {hi:.3g}; excursions clipped: {', '.join(outside)}"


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
