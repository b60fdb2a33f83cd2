"""`cpg simulate NETWORK_FILE --duration S --out DIR`: run one network file, write its spikes.

``DIR/spikes.csv``: ``step,time_s,neuron`` (neuron = 0-based index in file order,
time_s = step * h), one row per spike in time, then neuron order. With ``--traces``
also ``DIR/traces.csv``: ``step,time_s`` then ``v_<name>,g_<name>`` per neuron, the
state after each step. ``--mcap`` / ``--rrd`` write the same run as recordings.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import UserError
from cpg.model.network import load_network
from cpg.sim.kernel import simulate

NAME = "simulate"
HELP = "simulate a network file (YAML/JSON) and write its spikes (and traces) as CSV"


def add_arguments(parser) -> None:
    parser.add_argument("network", help="network file (YAML or JSON)")
    parser.add_argument("--duration", type=float, required=True, help="simulated time in s (steps 0 .. floor(T/h))")
    parser.add_argument("--out", required=True, help="output directory (created if needed)")
    parser.add_argument("--traces", action="store_true", help="also write traces.csv with v and g of every neuron")
    parser.add_argument("--mcap", help="also write the run as an MCAP recording to this file")
    parser.add_argument("--rrd", help="also write the run as a rerun .rrd recording to this file")


def _write_csv(df: pd.DataFrame, path: Path, float_format: str) -> None:
    try:
        df.to_csv(path, index=False, float_format=float_format)
    except OSError as exc:
        raise UserError(f"{path}: cannot write CSV ({exc.strerror})") from None


def run(args) -> int:
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise UserError(f"--duration must be a finite number > 0 s, got {args.duration}")
    net = load_network(args.network)
    recording = bool(args.mcap or args.rrd)
    result = simulate(net, args.duration, traces=args.traces or recording)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create directory ({exc.strerror})") from None
    steps, neurons = result.spikes(0)
    _write_csv(pd.DataFrame({"step": steps, "time_s": steps * net.h, "neuron": neurons}), out / "spikes.csv", "%.6f")
    written = [out / "spikes.csv"]
    if args.traces:
        n_steps = result.raster.shape[1]
        columns = {"step": np.arange(n_steps), "time_s": np.arange(n_steps) * net.h}
        for i, name in enumerate(net.names):
            columns[f"v_{name}"] = result.v[0, :, i]
            columns[f"g_{name}"] = result.g[0, :, i]
        _write_csv(pd.DataFrame(columns), out / "traces.csv", "%.17g")
        written.append(out / "traces.csv")
    if recording:
        from ..record import record_simulation, run_metadata

        meta = run_metadata(stage="simulate", extra={"network": str(args.network), "duration_s": repr(args.duration)})
        record_simulation(result, net, args.mcap, args.rrd, stage="simulate", metadata=meta)
        written += [Path(p) for p in (args.mcap, args.rrd) if p]
    print(f"{net.name}: {len(steps)} spikes of {net.n} neurons in {result.raster.shape[1]} steps; wrote "
          + ", ".join(map(str, written)))
    return 0
