"""Small HTML helpers for the report fragments every stage writes.

A stage writes ``results/<stage>/section.html``: one ``<section>`` built with these
helpers. Image and video ``src`` attributes are paths relative to the repository root;
the report builder (``reports/build_report.py``) inlines them so the final report is a
single self-contained file. Every `comparison_table` also embeds its rows, each with a
verdict (`VERDICTS`), as JSON in the fragment: the builder gathers them into the
scorecard at the top of the report.
"""

from __future__ import annotations

import html
import json
import math
import numbers
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd


def yes(ok: Any) -> str:
    """A check's cell: "yes" or "no" (html_table colours them by `good`)."""
    return "yes" if ok else "no"


def esc(text: Any) -> str:
    return html.escape(str(text))


def fmt(value: Any, digits: int = 4) -> str:
    """Numbers with `digits` significant digits; everything else as text."""
    if isinstance(value, (bool, np.bool_)) or value is None:
        return esc("" if value is None else bool(value))
    if isinstance(value, numbers.Integral):  # ints (Python or numpy) are counts: print every digit
        return esc(int(value))
    try:
        x = float(value)
    except (TypeError, ValueError):
        return esc(value)
    if math.isnan(x):
        return "–"
    if x != 0 and (abs(x) >= 1e6 or abs(x) < 1e-3):
        return esc(f"{x:.{digits - 1}e}")
    return esc(f"{x:.{digits}g}")


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _yes_no_class(value: str, good: str | None) -> str:
    """Colour a yes/no cell by what it means in its column: `good` is the answer that is good news
    ("yes" or "no"), or None for a column whose answer is neither (e.g. expected either way)."""
    if good is None:
        return "neutral"
    return "ok" if value == good else "bad"


def html_table(data: pd.DataFrame | Sequence[Mapping[str, Any]], *, caption: str | None = None,
               digits: int = 4, classes: str = "", good: Mapping[str, str | None] | None = None) -> str:
    """A table in a horizontal scroll box (wide tables never widen the page); numbers right-aligned, text left.

    yes/no cells are coloured by meaning, column by column: green where the answer is good news. A
    column's good answer is "yes" unless `good` names it ({"fell": "no"}, or None: not coloured)."""
    df = data if isinstance(data, pd.DataFrame) else pd.DataFrame(list(data))
    good = dict(good or {})
    unknown = [c for c in good if c not in df.columns]
    if unknown and len(df):
        raise ValueError(f"html_table: good names columns the table does not have: {unknown}")
    # column by column, so every column keeps its dtype (iterrows would upcast an int column
    # to float in a row that also holds floats); tolist() gives Python ints, floats, str
    columns = [df.iloc[:, k].tolist() for k in range(df.shape[1])]
    numeric = [bool(col) and all(_is_number(v) or v is None for v in col) for col in columns]
    num_attr = ' class="num"'
    head = "".join(f"<th{num_attr if num else ''}>{esc(c)}</th>" for c, num in zip(df.columns, numeric))
    rows = []
    for i in range(len(df)):
        cells = []
        for name, value in zip(df.columns, (col[i] for col in columns)):
            css = []
            if _is_number(value):
                css.append("num")
            if isinstance(value, str) and value in ("yes", "no"):
                css.append(_yes_no_class(value, good.get(name, "yes")))
            if isinstance(value, str) and value in VERDICTS:
                css.append("verdict-" + value.replace(" ", "-"))
            attr = f' class="{" ".join(css)}"' if css else ""
            cells.append(f"<td{attr}>{fmt(value, digits)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    table = f'<table class="{esc(classes)}">{cap}<thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>'
    return f'<div class="table-wrap">{table}</div>'


#: How a result compares with the thesis: as good (met), better (beaten), worse (missed), or
#: a qualitative statement or a quantity the thesis does not give (not comparable).
VERDICTS = ("met", "beaten", "missed", "not comparable")


def _as_number(value: Any) -> float | None:
    if _is_number(value):
        return float(value)
    return None


def verdict(row: Mapping[str, Any]) -> str:
    """A row's verdict: its own ``verdict`` if given; "not comparable" without a thesis value; else
    from ``match`` ("yes"/"no"), where a
    match with ``better`` ("lower"/"higher") and numbers strictly on that side of the thesis' is "beaten"."""
    explicit = row.get("verdict")
    if explicit:
        if explicit not in VERDICTS:
            raise ValueError(f"comparison row {row.get('quantity')!r}: verdict {explicit!r} is not one of {VERDICTS}")
        return explicit
    if str(row.get("thesis", "")).strip() in ("", "–", "-"):
        return "not comparable"  # the thesis gives no number: this project's own goal or measurement
    match = row.get("match", "")
    if match == "no":
        return "missed"
    if match != "yes":
        return "not comparable"
    better = row.get("better")
    thesis, ours = _as_number(row.get("thesis")), _as_number(row.get("ours"))
    if better in ("lower", "higher") and thesis is not None and ours is not None:
        if (ours < thesis) if better == "lower" else (ours > thesis):
            return "beaten"
    return "met"


def _plain(value: Any, digits: int = 4) -> Any:
    """JSON-safe value for the scorecard (numbers stay numbers, NaN becomes None)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return None if math.isnan(float(value)) else float(value)
    return "" if value is None else str(value)


def comparison_table(rows: Iterable[Mapping[str, Any]], caption: str = "Thesis vs this project") -> str:
    """Rows with keys quantity, thesis, ours, unit and optionally match ("yes"/"no"), better
    ("lower"/"higher"), verdict and note; shown with a verdict column, and embedded for the scorecard.
    A row whose thesis value is empty or "–" is "not comparable" (its match, if any, is this project's goal)."""
    rows = list(rows)
    cols = ["quantity", "thesis", "ours", "unit", "match", "verdict", "note"]
    shown = [{**{c: r.get(c, "") for c in cols}, "verdict": verdict(r)} for r in rows]
    df = pd.DataFrame(shown, columns=cols)
    df = df[[c for c in cols if (df[c].astype(str) != "").any()]]
    card = [{"quantity": str(r["quantity"]), "thesis": _plain(r["thesis"]), "ours": _plain(r["ours"]),
             "unit": _plain(r["unit"]), "verdict": r["verdict"], "table": caption} for r in shown]
    data = json.dumps(card, ensure_ascii=False, allow_nan=False).replace("</", "<\\/")
    return (html_table(df, caption=caption, classes="comparison")
            + f'\n<script type="application/json" class="cpg-scorecard">{data}</script>')


def figure(path: str | Path, caption: str = "", width: str | None = None) -> str:
    """An image, or a video for ``.mp4`` / ``.webm`` (looping, muted, with controls).

    A ``.gif`` with an ``.mp4`` of the same name beside it is shown as the MP4: the
    animation writer (`cpg.plots.angles.animate_gait`) leaves one only when it is smaller.
    """
    if Path(path).suffix.lower() == ".gif" and Path(path).with_suffix(".mp4").is_file():
        path = Path(path).with_suffix(".mp4")
    style = f' style="max-width:{width}"' if width else ""
    cap = f"<figcaption>{esc(caption)}</figcaption>" if caption else ""
    src = esc(Path(path).as_posix())
    if Path(path).suffix.lower() in (".mp4", ".webm"):
        kind = "video/mp4" if Path(path).suffix.lower() == ".mp4" else "video/webm"
        media = (f'<video controls loop muted autoplay playsinline{style} title="{esc(caption)}">'
                 f'<source src="{src}" type="{kind}"></video>')
    else:
        media = f'<img src="{src}" alt="{esc(caption)}"{style}>'
    return f"<figure>{media}{cap}</figure>"


def paragraph(text: str) -> str:
    return f"<p>{esc(text)}</p>"


def section(stage: str, title: str, *parts: str) -> str:
    return f'<section id="{esc(stage)}">\n<h2>{esc(title)}</h2>\n' + "\n".join(parts) + "\n</section>\n"


def write_section(path: str | Path, stage: str, title: str, *parts: str) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(section(stage, title, *parts))


QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def quantile_table(runs: pd.DataFrame, by: Sequence[str], columns: Sequence[str],
                   quantiles: Sequence[float] = QUANTILES) -> pd.DataFrame:
    """One row per group of `by` and column: run count, mean and the given quantiles.

    Statistics over many seeds are shown as distributions, so a section's tables keep one row
    per target however many seeds ran (linear interpolation between order statistics).
    """
    if runs.empty:
        raise ValueError("quantile_table needs at least one run")
    rows = []
    for key, group in runs.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        for column in columns:
            values = group[column].to_numpy(dtype=float)
            row = dict(zip(by, key), quantity=column, runs=int(len(values)), mean=float(values.mean()))
            row.update({f"q{round(100 * q):02d}": float(np.quantile(values, q)) for q in quantiles})
            rows.append(row)
    return pd.DataFrame(rows)


def count_summary(values: Iterable[Any]) -> str:
    """How often each value occurs, e.g. "3 ×40, 4 ×60": one short cell however many runs."""
    counts = pd.Series(list(values)).value_counts().sort_index()
    return ", ".join(f"{fmt(value)} ×{int(n)}" for value, n in counts.items())


def seed_summary(seeds: Sequence[int]) -> str:
    """A seed list for a caption: listed when short, else its count and range."""
    seeds = sorted(int(s) for s in seeds)
    if len(seeds) <= 10:
        return ", ".join(map(str, seeds))
    return f"{len(seeds)} seeds, {seeds[0]} .. {seeds[-1]}"
