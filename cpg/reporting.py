"""Small HTML helpers for the report fragments every stage writes.

A stage writes ``results/<stage>/section.html``: one ``<section>`` built with these
helpers. Image ``src`` attributes are paths relative to the repository root; the
report builder (``reports/build_report.py``) inlines them so the final report is a
single self-contained file.
"""

from __future__ import annotations

import html
import math
import numbers
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd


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


def html_table(data: pd.DataFrame | Sequence[Mapping[str, Any]], *, caption: str | None = None,
               digits: int = 4, classes: str = "") -> str:
    df = data if isinstance(data, pd.DataFrame) else pd.DataFrame(list(data))
    head = "".join(f"<th>{esc(c)}</th>" for c in df.columns)
    rows = []
    # column by column, so every column keeps its dtype (iterrows would upcast an int column
    # to float in a row that also holds floats); tolist() gives Python ints, floats, str
    columns = [df.iloc[:, k].tolist() for k in range(df.shape[1])]
    for i in range(len(df)):
        cells = []
        for value in (col[i] for col in columns):
            css = ""
            if isinstance(value, str) and value in ("yes", "no"):
                css = f' class="{"ok" if value == "yes" else "bad"}"'
            cells.append(f"<td{css}>{fmt(value, digits)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    return f'<table class="{esc(classes)}">{cap}<thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>'


def comparison_table(rows: Iterable[Mapping[str, Any]], caption: str = "Thesis vs this project") -> str:
    """Rows with keys quantity, thesis, ours, unit and optionally match ("yes"/"no") and note."""
    cols = ["quantity", "thesis", "ours", "unit", "match", "note"]
    df = pd.DataFrame([{c: r.get(c, "") for c in cols} for r in rows])
    df = df[[c for c in cols if (df[c].astype(str) != "").any()]]
    return html_table(df, caption=caption, classes="comparison")


def figure(path: str | Path, caption: str = "", width: str | None = None) -> str:
    style = f' style="max-width:{width}"' if width else ""
    cap = f"<figcaption>{esc(caption)}</figcaption>" if caption else ""
    return f'<figure><img src="{esc(Path(path).as_posix())}" alt="{esc(caption)}"{style}>{cap}</figure>'


def paragraph(text: str) -> str:
    return f"<p>{esc(text)}</p>"


def section(stage: str, title: str, *parts: str) -> str:
    return f'<section id="{esc(stage)}">\n<h2>{esc(title)}</h2>\n' + "\n".join(parts) + "\n</section>\n"


def write_section(path: str | Path, stage: str, title: str, *parts: str) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(section(stage, title, *parts))
