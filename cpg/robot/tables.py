"""Reading the robot's thesis tables (redbot_geometry.csv, table01) with one-line errors."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from cpg.errors import UserError


def read_table(path: str | Path, required: Sequence[str], text: Sequence[str] = ()) -> pd.DataFrame:
    """The CSV with its required columns present and, unless named in `text`, numeric."""
    try:
        df = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise UserError(f"{path}: cannot read ({exc})") from None
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise UserError(f"{path}: missing column {missing[0]!r}")
    for c in (c for c in required if c not in text):
        values = pd.to_numeric(df[c], errors="coerce")
        bad = np.flatnonzero(values.isna() & df[c].notna())
        if len(bad):
            raise UserError(f"{path}: row {bad[0] + 2}, column {c!r}: {df[c].iloc[bad[0]]!r} is not a number")
    return df
