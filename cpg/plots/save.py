"""The one way a stage's figure is written (issue 25 item 5: the stages' own `_save` copies differed in dpi and
cropping): optional tight layout, the folder made, saved at the figure module's dpi, closed. Each figure module
states its style once (`_save = partial(save_figure, dpi=..., ...)`), so its PNGs stay what they were."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save_figure(fig, path: str | Path, *, dpi: int, tight_layout: bool = False, crop: bool = False) -> None:
    """Write `fig` to `path` at `dpi` (`tight_layout`: fig.tight_layout() first; `crop`: bbox_inches="tight",
    whole titles and labels, never cropped) and close it."""
    if tight_layout:
        fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, **({"bbox_inches": "tight"} if crop else {}))
    plt.close(fig)
