"""``python -m cpg.record.compare A.rrd B.rrd``: are two .rrd recordings equal in content (exit 0) or not (1)?"""

from __future__ import annotations

import argparse
import sys

from cpg.errors import UserError

from .rrd import rrd_differences


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m cpg.record.compare",
                                description="Do two rerun recordings hold the same data? Exit 0 if equal, "
                                            "1 if not (the differences are printed), 2 for bad arguments.")
    p.add_argument("a", metavar="A.rrd", help="first recording")
    p.add_argument("b", metavar="B.rrd", help="second recording")
    return p


def main(argv: list[str]) -> int:
    args = parser().parse_args(argv)
    try:
        diffs = rrd_differences(args.a, args.b)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print("\n".join(diffs) if diffs else f"equal: {args.a} and {args.b} hold the same data")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
