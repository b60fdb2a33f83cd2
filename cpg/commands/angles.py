"""`cpg angles FILE --duration S --out DIR`: run a controller tick by tick and write its joint commands.

FILE is a controller file (docs/controller.md: network, frozen readout, limits, start-up
state) or a network file with a joint mapping (its ``meta.joints`` or ``--joints FILE``);
a network is first made into a cold-start controller calibrated on ``--scale-from`` .. the
end of the run. Writes ``angles.csv`` (tick, time_s, <joint>_deg: one row per servo tick,
the command sent), ``spikes.csv`` (step, time_s, neuron: the columns of `cpg simulate`, the
update counted from the start of the run) and the recordings (MCAP + .rrd).
On a controller file the pipeline wrote, the same --duration reproduces the pipeline's
CSV exactly (the pipeline runs the same instance).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cpg.commands.common import (
    Progress, add_number_format_argument, add_output_argument, add_recording_arguments, make_output_dir,
    nonnegative_seconds, output_dir, positive_seconds, recordings, spike_rows, SPIKE_COLUMNS,
)
from cpg.errors import UsageError, UserError
from cpg.io.csv import CsvWriter, command_column_names, command_columns
from cpg.io.yaml import read_yaml
from cpg.model.controller import controller_from_dict, is_controller_file
from cpg.sim.backends import BACKENDS
import cpg.firmware  # noqa: F401  (registers the controller backend c)
from cpg.sim.backends import make_instance

NAME = "angles"
HELP = "run a controller (or a network with a joint mapping) tick by tick into joint commands"
#: ticks per call of the backend: progress granularity, bounded memory per chunk
CHUNK_TICKS = 500


def add_arguments(parser) -> None:
    parser.add_argument("controller", help="controller file, or a network file with meta.joints (or --joints)")
    parser.add_argument("--duration", type=positive_seconds, required=True, metavar="S", help="run length in s (whole ticks)")
    add_output_argument(parser)
    parser.add_argument("--joints", metavar="FILE", help="joint mapping YAML for a network file (overrides its meta.joints)")
    parser.add_argument("--scale-from", type=nonnegative_seconds, default=0.0, metavar="S",
                        help="network files only: s; the scale is calibrated on t >= this (skip the start-up)")
    parser.add_argument("--backend", choices=sorted(BACKENDS), default=None,
                        help="controller backend (default numba; c for --number-format fixed)")
    add_number_format_argument(parser, "--dtype", default="float64",
                               help="arithmetic: float64, float32 (every backend), fixed (the firmware's fixed point, "
                                    "backend c); default float64")
    parser.add_argument("--cold", action="store_true", help="start from rest instead of the file's start-up state")
    add_recording_arguments(parser)


def _controller(args):
    from cpg.model.network import network_from_dict
    from cpg.protocols.controller_design import Limits, design_controller
    from cpg.model.readout import joint_mapping_from_dict, load_joint_mapping
    from cpg.sim.kernel import steps_for

    data = read_yaml(args.controller, "controller or network file")
    if is_controller_file(data):
        if args.joints:
            raise UsageError("--joints applies to network files; a controller file has its own readout")
        return controller_from_dict(data, str(args.controller))
    net = network_from_dict(data, str(args.controller))
    if "name" not in (data or {}):
        from dataclasses import replace

        net = replace(net, name=Path(args.controller).stem)
    if args.joints:
        mapping = load_joint_mapping(args.joints)
    elif "joints" in net.meta:
        mapping = joint_mapping_from_dict({"joints": net.meta["joints"]}, f"{args.controller}: meta")
    else:
        raise UserError(f"{args.controller}: no meta.joints section; give a joint mapping with --joints FILE")
    if args.scale_from >= args.duration:
        raise UsageError(f"--scale-from ({args.scale_from} s) must be shorter than --duration ({args.duration} s)")
    # the scale is calibrated on a simulation of the whole run, held in memory
    _check_size(args, steps_for(args.duration, net.h), net.n, str(args.controller), "calibrating the scale on it")
    # a bare network knows no joint limits: nothing is clamped
    wide = Limits({kind: (-math.inf, math.inf) for kind in {j.name.rsplit("_", 1)[-1] for j in mapping.joints}})
    k0 = int(round(args.scale_from / net.h))
    return design_controller(net, mapping, wide, (k0, steps_for(args.duration, net.h)), None,
                             name=net.name, provenance={"source": str(args.controller)})


def _check_size(args, n_steps: int, neurons: int, source: str, what: str) -> None:
    """`cpg simulate`'s work limits: at most MAX_RUN_STEPS updates, and what is held in memory must fit."""
    from cpg.commands.simulate import MAX_RUN_STEPS, MEMORY_FRACTION, RECORDED_COPIES, available_memory_bytes
    from cpg.model.network import TRACE_BYTES_PER_NEURON_STEP

    if n_steps > MAX_RUN_STEPS:
        raise UsageError(f"--duration {args.duration!r} s is {n_steps} updates of {source}: more than "
                         f"{MAX_RUN_STEPS:.0e} would run for days; check --duration")
    need = n_steps * neurons * TRACE_BYTES_PER_NEURON_STEP * RECORDED_COPIES  # raster, traces and the recorder's copies, as `cpg simulate` counts
    budget = MEMORY_FRACTION * available_memory_bytes()
    if need > budget:
        raise UsageError(f"--duration {args.duration!r} s is {n_steps} updates of {neurons} neurons: {what} needs "
                         f"about {need / 2**30:.3g} GiB of memory, more than the {budget / 2**30:.3g} GiB this machine "
                         "can spare; shorten --duration" + (" or add --no-record" if "record" in what else ""))


def run(args) -> int:
    out = output_dir(args.out)
    recs = recordings(args, out, "angles")
    ctl = _controller(args)
    if args.cold:
        ctl = ctl.with_startup("cold")
    n_ticks = int(math.floor(args.duration / ctl.servo_tick_s + 1e-9))
    if n_ticks < 1:
        raise UserError(f"--duration {args.duration} s is shorter than one servo tick ({ctl.servo_tick_s} s): "
                        "there would be no commands")
    n_steps = n_ticks * ctl.steps_per_tick
    _check_size(args, n_steps, ctl.network.n if recs.any else 0, str(args.controller), "recording the run")
    if args.backend is None:  # the firmware's fixed point exists only as the C build
        args.backend = "c" if args.number_format == "fixed" else "numba"
    inst = make_instance(ctl, args.backend, args.number_format)
    make_output_dir(out)
    kept = []  # the chunks, only when the run is recorded; without recordings memory stays fixed
    clamped_total = np.zeros(len(ctl.joint_names), dtype=np.int64)
    names = ctl.network.names
    tick_s = ctl.steps_per_tick * ctl.network.h
    columns = command_column_names(ctl.joint_names)
    # angles.csv is renamed into place first: if that fails, spikes.csv (still a temporary file) goes too
    with CsvWriter(out / "spikes.csv", list(SPIKE_COLUMNS), "spikes CSV") as spikes, \
            CsvWriter(out / "angles.csv", columns, "angles CSV") as angles, \
            Progress(n_ticks, f"{ctl.name}: ticks") as progress:
        done = 0
        while done < n_ticks:
            chunk = min(CHUNK_TICKS, n_ticks - done)
            r = inst.run(chunk)
            ticks = done + np.arange(chunk)
            angles.write_columns(command_columns(ticks, tick_s, ctl.joint_names, r.commands_deg))
            steps, neurons = r.spikes()
            spikes.write_columns(spike_rows(steps + done * ctl.steps_per_tick, neurons, names, ctl.network.h))
            clamped_total += r.clamped.sum(axis=0)
            if recs.any:
                kept.append(r)
            done += chunk
            progress(done)
        progress.close()
        if recs.any:  # written before the CSVs are renamed into place: a failing recording leaves no CSV
            from cpg.readout.angles import record_controller_run
            from cpg.record import run_metadata

            result = _concatenate(kept)
            kept.clear()
            with Progress.status(f"{ctl.name}: writing {', '.join(p.name for p in recs.paths())}"):
                record_controller_run(result, ctl, recs.mcap, recs.rrd, run_metadata(stage="angles", extra={
                    "controller": str(args.controller), "controller_sha256": _sha256(args.controller),
                    "backend": args.backend, "dtype": args.number_format}))
    clamped = {name: int(c) for name, c in zip(ctl.joint_names, clamped_total) if c}
    written = ["angles.csv", "spikes.csv"] + [p.name for p in recs.paths()]
    print(f"wrote {', '.join(str(out / w) for w in written)} ({n_ticks} ticks of {ctl.servo_tick_s * 1000:g} ms, "
          f"joints: {', '.join(ctl.joint_names)}; clamped commands: {clamped or 'none'})")
    return 0


def _sha256(path) -> str:
    """The controller file's sha256: `cpg hw compare` matches a recording to a run by it."""
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _concatenate(runs):
    from dataclasses import replace

    first = runs[0]
    if len(runs) == 1:
        return first
    return replace(first, raster=np.concatenate([r.raster for r in runs]),
                   angles_deg=np.concatenate([r.angles_deg for r in runs]),
                   commands_deg=np.concatenate([r.commands_deg for r in runs]),
                   clamped=np.concatenate([r.clamped for r in runs]), v=None, g=None)

