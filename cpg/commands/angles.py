"""`cpg angles NETWORK_FILE --duration S --out DIR`: spikes -> filter -> scaled joint angles.

The joint mapping comes from the network file's ``meta: {joints: [...]}`` section or,
if given, from ``--joints FILE`` (same layout; see cpg/angles.py). Writes
``angles.csv`` (one row per 20 ms servo tick: time_s and one column per joint, deg),
and, unless --no-record, ``angles.mcap`` and ``angles.rrd`` (spikes, angles, feet, and
the stick figure when the mapping has left/right hip and knee).
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from cpg.readout.angles import (SERVO_TICK_S, check_run_window, joint_mapping_from_dict, load_joint_mapping, record_angle_run,
                      run_angles)
from ..errors import UserError
from cpg.model.network import load_network

NAME = "angles"
HELP = "run a network file through summing, the low-pass filter and scaling into joint angles"


def add_arguments(parser) -> None:
    parser.add_argument("network", help="network file (YAML/JSON) with a meta.joints section, or use --joints")
    parser.add_argument("--duration", type=float, required=True, help="simulated time in s")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--joints", help="joint mapping YAML (overrides the network file's meta.joints)")
    parser.add_argument("--scale-from", type=float, default=0.0,
                        help="s; extremes for the scaling are taken from t >= this (skip the start-up)")
    parser.add_argument("--no-record", action="store_true", help="skip the MCAP and .rrd recordings")


def run(args) -> int:
    check_run_window(args.duration, args.scale_from, duration_name="--duration", scale_name="--scale-from")
    if math.floor(args.duration / SERVO_TICK_S + 1e-9) < 1:
        raise UserError(f"--duration {args.duration} s is shorter than one servo tick ({SERVO_TICK_S} s): "
                        "there would be no angle samples")
    net = load_network(args.network)
    if args.joints:
        mapping = load_joint_mapping(args.joints)
    elif "joints" in net.meta:
        mapping = joint_mapping_from_dict({"joints": net.meta["joints"]}, f"{args.network}: meta")
    else:
        raise UserError(f"{args.network}: no meta.joints section; give a joint mapping with --joints FILE")
    result = run_angles(net, mapping, args.duration, scale_from_s=args.scale_from)
    t, angles = result.servo_samples(0.0, args.duration)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create directory ({exc.strerror})") from None
    csv_path = out / "angles.csv"
    try:
        pd.DataFrame({"time_s": t, **{f"{k}_deg": v for k, v in angles.items()}}).to_csv(
            csv_path, index=False, float_format="%.6g")
    except OSError as exc:
        raise UserError(f"{csv_path}: cannot write angles CSV ({exc.strerror})") from None
    if not args.no_record:
        from ..record import run_metadata

        record_angle_run(result, net, out / "angles.mcap", out / "angles.rrd",
                         run_metadata(stage="angles", extra={"network": str(args.network)}))
    written = ["angles.csv"] + ([] if args.no_record else ["angles.mcap", "angles.rrd"])
    print(f"wrote {', '.join(str(out / w) for w in written)} ({len(t)} samples, joints: {', '.join(mapping.names)})")
    return 0
