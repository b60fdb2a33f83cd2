"""`cpg simulate NETWORK_FILE --duration S --out DIR`: run one network file, write its spikes.

``DIR/spikes.csv``: ``step,time_s,neuron`` (neuron = its name in the file, time_s =
step * h), one row per spike in time, then neuron order: the columns of every command
(`cpg.commands.common.SPIKE_COLUMNS`). With ``--traces``
also ``DIR/traces.csv``: ``step,time_s`` then ``v_<name>,g_<name>`` per neuron, the
state after each step. Recordings (MCAP and .rrd) as every command writes them
(`cpg.commands.common`): ``DIR/simulate.mcap`` and ``DIR/simulate.rrd`` unless
``--no-record``, or where ``--mcap`` / ``--rrd`` say; they hold the spikes, and the
membrane traces only with ``--traces`` (writing every sample is most of a long run's time).

Any duration runs in fixed memory: the simulation advances in chunks (`cpg.sim.stream`) and
every chunk goes to disk before the next. Only the recordings need the whole run in memory;
their size is estimated before any work, and a run whose recordings would not fit is refused
with the estimate (``--no-record`` runs it). Outputs appear only when complete.
"""

from __future__ import annotations

import contextlib
import shutil

import numpy as np

from cpg.commands.common import (SPIKE_COLUMNS, Progress, add_output_argument, add_recording_arguments,
                                 make_output_dir, output_dir, positive_seconds, recordings, spike_rows)
from cpg.errors import UsageError, UserError
from cpg.io.config import MEMORY_FRACTION
from cpg.io.csv import CsvWriter
from cpg.sim.stream import chunk_bytes, stream_simulation
from cpg.model.network import TRACE_BYTES_PER_NEURON_STEP, load_network
from cpg.sim.kernel import SimResult, steps_for

NAME = "simulate"
HELP = "simulate a network file (YAML/JSON) and write its spikes (and traces) as CSV"
#: A run shorter than this many steps says nothing about the network (and is usually a unit slip).
MIN_RUN_STEPS = 10
#: More steps than this would run for days (about 1e7 neuron-steps/s on one core): a unit slip in h or --duration.
MAX_RUN_STEPS = 10**10
#: What a recorded run holds per neuron-step, counted twice: the run's arrays and the recorder's copies.
RECORDED_COPIES = 2
#: Characters per neuron and trace row, for the disk estimate (repr of a float is at most 24).
_TRACE_CHARS_PER_NEURON = 2 * 23


def add_arguments(parser) -> None:
    parser.add_argument("network", help="network file (YAML or JSON)")
    parser.add_argument("--duration", type=positive_seconds, required=True, metavar="S",
                        help="simulated time in s (steps 0 .. floor(T/h))")
    add_output_argument(parser)
    parser.add_argument("--traces", action="store_true",
                        help="also write traces.csv with v and g of every neuron (and put them in the recordings)")
    add_recording_arguments(parser)


def available_memory_bytes() -> int:
    """Memory available now (MemAvailable on Linux), else the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    from cpg.io.config import memory_bytes

    return memory_bytes()


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def run(args) -> int:
    out = output_dir(args.out)
    rec = recordings(args, out, NAME)
    net = load_network(args.network)
    n_steps = steps_for(args.duration, net.h)
    if n_steps < MIN_RUN_STEPS:
        raise UsageError(f"--duration {args.duration!r} s is {n_steps} step(s) of h = {net.h!r} s "
                         f"({args.network}); a run needs at least {MIN_RUN_STEPS} steps")
    if n_steps > MAX_RUN_STEPS:
        raise UsageError(f"--duration {args.duration!r} s is {n_steps} steps of h = {net.h!r} s ({args.network}): "
                         f"more than {MAX_RUN_STEPS:.0e} steps would run for days; check h and --duration")
    # raster (1 byte) and, with --traces, v and g (16 bytes) per neuron-step, and the recorder's copies
    record_bytes = n_steps * net.n * (TRACE_BYTES_PER_NEURON_STEP if args.traces else 1) * RECORDED_COPIES if rec.any else 0
    need = chunk_bytes(net.n, args.traces) * 4 + record_bytes
    budget = MEMORY_FRACTION * available_memory_bytes()
    if need > budget:
        raise UsageError(
            f"--duration {args.duration!r} s is {n_steps} steps of {net.n} neurons: the recordings would need "
            f"about {_gib(need)} of memory, more than the {_gib(budget)} this machine can spare; "
            "add --no-record (spikes and traces stream to disk in fixed memory) or shorten --duration")
    if args.traces:
        row = 2 * (len(str(n_steps)) + 1) + 10 + net.n * _TRACE_CHARS_PER_NEURON
        disk = n_steps * row
        probe = out if out.exists() else out.parent
        free = shutil.disk_usage(probe).free
        if disk > 0.9 * free:
            raise UserError(f"traces.csv of {n_steps} steps would take up to {_gib(disk)}, but {probe} has only "
                            f"{_gib(free)} free; shorten --duration or leave out --traces")
    make_output_dir(out)
    h = net.h
    names = net.names
    kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    n_spikes = 0
    trace_columns = ["step", "time_s"] + [f"{q}_{name}" for name in names for q in ("v", "g")]
    with contextlib.ExitStack() as stack:
        spikes = stack.enter_context(CsvWriter(out / "spikes.csv", list(SPIKE_COLUMNS), "spikes CSV"))
        traces = (stack.enter_context(CsvWriter(out / "traces.csv", trace_columns, "traces CSV"))
                  if args.traces else None)
        bar = stack.enter_context(Progress(n_steps, f"{net.name}: {n_steps} steps"))

        def on_chunk(first: int, raster: np.ndarray, v, g) -> None:
            nonlocal n_spikes
            steps, neurons = np.nonzero(raster)
            spikes.write_columns(spike_rows(steps.astype(np.int64) + first, neurons, names, h))
            n_spikes += len(steps)
            if traces is not None:
                k = first + np.arange(raster.shape[0], dtype=np.int64)
                cols = {"step": k, "time_s": k * h}
                for i, name in enumerate(names):
                    cols[f"v_{name}"] = v[:, i]
                    cols[f"g_{name}"] = g[:, i]
                traces.write_columns(cols)
            if rec.any:
                kept.append((raster.copy(), None if v is None else v.copy(), None if g is None else g.copy()))

        stream_simulation(net, n_steps, on_chunk, traces=args.traces, progress=bar)
        bar.close()
        if rec.any:
            with Progress.status(f"{net.name}: writing {', '.join(p.name for p in rec.paths())}"):
                _record(net, kept, rec, args)
    written = [out / "spikes.csv"] + ([out / "traces.csv"] if args.traces else []) + rec.paths()
    print(f"{net.name}: {n_spikes} spikes of {net.n} neurons in {n_steps} steps; wrote "
          + ", ".join(map(str, written)))
    return 0


def _record(net, kept, rec, args) -> None:
    """The whole run as MCAP and .rrd (written before the CSVs are renamed into place)."""
    from cpg.record import record_simulation, run_metadata

    raster = np.concatenate([r for r, _, _ in kept])[None]
    v = np.concatenate([x for _, x, _ in kept])[None] if args.traces else None  # membrane traces: only if asked
    g = np.concatenate([x for _, _, x in kept])[None] if args.traces else None
    kept.clear()
    n_steps = raster.shape[1]
    result = SimResult(raster=raster, steps_run=np.array([n_steps]), sequence_steps=np.zeros((1, 0), dtype=np.int64),
                       capture_steps=np.zeros((1, 0), dtype=np.int64), diverged=np.full((1, 2), -1, dtype=np.int64),
                       v=v, g=g, h=net.h)
    meta = run_metadata(stage=NAME, extra={"network": str(args.network), "duration_s": repr(args.duration)})
    before = {p: _stamp(p) for p in rec.paths()}
    try:
        record_simulation(result, net, rec.mcap, rec.rrd, stage=NAME, metadata=meta)
    except BaseException:
        for p, stamp in before.items():  # remove what this run half-wrote; an older file left alone stays
            if _stamp(p) != stamp:
                with contextlib.suppress(OSError):
                    p.unlink()
        raise


def _stamp(path):
    try:
        st = path.stat()
        return (st.st_ino, st.st_mtime_ns, st.st_size)
    except OSError:
        return None
