"""`cpg firmware export CONTROLLER --number-format fixed|float32|float64 --out DIR [--build host,cortex-m3,avr]`.

Writes the controller as C around the portable core of firmware/ (generated header and
constants, a copy of the core and HALs, a Makefile, manifest.json; docs/firmware.md), so
that ``make -C DIR host|cortex-m3|avr`` builds it. ``fixed`` chooses its scales from a
``--range-run`` seconds simulation with ``--headroom``; a controller that does not fit is
refused with one line naming the parameter and its range. Every export is built for the host
and run against float64 over the range run; its worst angle error is printed, and past
``--tolerance`` degrees (default 1) the export is refused unless ``--accept-error`` is given.
Nothing is written before every check passed. ``--build`` also runs make.
"""

from __future__ import annotations

import argparse
import math

from cpg.commands.common import Progress, add_number_format_argument, add_output_argument, output_dir, positive_seconds
from cpg.errors import UsageError
from cpg.firmware.build import TARGETS, make
from cpg.firmware.export import DEFAULT_TOLERANCE_DEG, export
from cpg.firmware.fixed import FixedSettings
from cpg.model.controller import load_controller

NAME = "firmware"
HELP = "export a controller as C firmware (host, Cortex-M3, AVR, dsPIC30F4011) and build it"


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="firmware_command", metavar="ACTION")
    sub.required = True
    p = sub.add_parser("export", help="write the generated C, Makefile and manifest for a controller file")
    p.add_argument("controller", help="controller file (docs/controller.md)")
    add_number_format_argument(p, "--format", default=None, help="number format of the tick path (required)")
    add_output_argument(p)
    p.add_argument("--range-run", type=positive_seconds, default=60.0, metavar="S",
                   help="seconds simulated to measure the ranges the fixed-point scales must hold (default 60)")
    p.add_argument("--headroom", type=_number_at_least(1.0), default=FixedSettings.headroom,
                   help="factor between the largest simulated magnitude and the int32 limit (default 4)")
    p.add_argument("--tolerance", type=_number_at_least(0.0), default=DEFAULT_TOLERANCE_DEG, metavar="DEG",
                   help="largest angle error against float64 over the range run before the export is refused "
                        f"(default {DEFAULT_TOLERANCE_DEG:g} deg)")
    p.add_argument("--accept-error", action="store_true",
                   help="export even when the format is further than --tolerance from float64 (the error is printed)")
    p.add_argument("--build", default="", metavar="TARGETS",
                   help=f"comma-separated make targets to build after exporting ({', '.join(TARGETS)})")


def _number_at_least(low: float):
    """argparse type: a finite number >= low (``inf`` and ``nan`` are usage errors)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not (math.isfinite(value) and value >= low):
            raise argparse.ArgumentTypeError(f"must be a finite number >= {low:g}, got {text!r}")
        return value
    return parse


def run(args) -> int:
    targets = [t for t in args.build.split(",") if t]
    unknown = sorted(set(targets) - set(TARGETS) - {"host-lib"})
    if unknown:
        raise UsageError(f"--build: unknown target(s) {', '.join(unknown)}; choose from {', '.join(TARGETS)}")
    out = output_dir(args.out)
    ctl = load_controller(args.controller)
    with Progress.status(f"{ctl.name}: {args.range_run:g} s range run, {args.number_format} export, host build and check"):
        result = export(ctl, args.number_format, out, source=args.controller, range_duration_s=args.range_run,
                        fixed_settings=FixedSettings(headroom=args.headroom),
                        tolerance_deg=None if args.accept_error else args.tolerance)
    for target in targets:
        with Progress.status(f"{ctl.name}: make {target}"):
            make(out, target)
    scales = result.manifest["scales"]
    detail = f"; v formats Q{min(scales['v_frac'])}..Q{max(scales['v_frac'])}" if scales else ""
    m = result.measured
    beyond = f" (beyond --tolerance {args.tolerance:g} deg: exported on --accept-error)" \
        if m.max_angle_error_deg > args.tolerance else ""
    print(f"{ctl.name}: {m.describe(args.number_format)}{beyond}")
    print(f"{ctl.name}: {args.number_format} firmware in {out}{detail}; build with make -C {out} host|cortex-m3|avr")
    return 0
