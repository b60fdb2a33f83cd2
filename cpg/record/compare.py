"""``python -m cpg.record.compare A.rrd B.rrd``: are two .rrd recordings equal in content (exit 0) or not (1)?"""

from __future__ import annotations

import sys

from cpg.errors import UserError

from .rrd import rrd_differences


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m cpg.record.compare A.rrd B.rrd", file=sys.stderr)
        return 2
    try:
        diffs = rrd_differences(*argv)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print("\n".join(diffs) if diffs else f"equal: {argv[0]} and {argv[1]} hold the same data")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
