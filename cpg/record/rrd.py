"""Reading .rrd files through rerun's own API (``rerun.chunk.RrdReader``) and comparing two of them.

``rerun rrd compare`` cannot show two of this project's recordings equal (row ids are
time-based, and even a file against itself fails with ``--unordered``), so equality is
decided here on content: the recording's application and recording ids, and for every
entity the multiset of its rows (timeline values and components) with rerun's row ids
left out. Chunk boundaries do not matter. The layout (blueprint) is not compared: rerun
gives its views random ids.

    python -m cpg.record.compare a.rrd b.rrd   # prints the differences, exit 1 if there are any
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from cpg.errors import UserError

ROW_ID = "rerun.controls.RowId"


def _reader(path: str | Path):
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: no such .rrd recording")
    try:
        return RrdReader(str(path))
    except Exception as exc:  # noqa: BLE001 - rerun raises its own error types
        raise UserError(f"{path}: not a readable .rrd recording ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


def rrd_rows(path: str | Path) -> dict[str, Counter]:
    """Per entity path (static rows marked ``[static]``), a multiset of its rows as canonical text."""
    reader = _reader(path)
    rows: dict[str, Counter] = {}
    for store in reader.recordings():
        rows.setdefault("[store]", Counter())[f"{store.application_id} {store.recording_id}"] += 1
        for chunk in reader.stream(store=store).to_chunks():
            key = chunk.entity_path + (" [static]" if chunk.is_static else "")
            bucket = rows.setdefault(key, Counter())
            for row in chunk.to_record_batch().to_pylist():
                row.pop(ROW_ID, None)
                bucket[repr(sorted(row.items()))] += 1
    return rows


def rrd_differences(a: str | Path, b: str | Path, limit: int = 10) -> list[str]:
    """What differs between the content of two .rrd recordings (empty list: equal), at most ``limit`` lines."""
    left, right = rrd_rows(a), rrd_rows(b)
    out = []
    for entity in sorted(set(left) | set(right)):
        la, rb = left.get(entity, Counter()), right.get(entity, Counter())
        if la == rb:
            continue
        only_a, only_b = la - rb, rb - la
        line = f"{entity}: {sum(only_a.values())} row(s) only in {a}, {sum(only_b.values())} only in {b}"
        example = next(iter(only_a or only_b))
        out.append(f"{line} (e.g. {example[:160]})")
        if len(out) >= limit:
            out.append("...")
            break
    return out


def rrd_equal(a: str | Path, b: str | Path) -> bool:
    """True when two .rrd recordings hold the same data (see the module docstring for what is compared)."""
    return not rrd_differences(a, b, limit=1)
