"""The pipeline config checked for the stages: the schema, then what a schema cannot say.

`check_pipeline_config` runs in ``workflow/rules/common.smk`` before Snakemake plans a single
job, so ``snakemake -n`` refuses exactly what the real run would refuse. Reading, layering and
the schema are `cpg.io.config`'s; the cross-field check (`cross_check`) here covers bounds
ordered, windows inside their runs, frequencies that the network step and the half-centre can
represent, filter cut-offs below the step's Nyquist frequency, the human frequency its
oscillator can give, and run sizes the machine can hold. docs/input_checks.md lists every check.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from cpg.errors import UserError
from cpg.io.config import (
    DEFAULT_CONFIG, DEFAULT_SCHEMA, Sources, _walk, check_data_files, config_error, memory_bytes, read_config,
    read_layers, validate_schema,
)
from cpg.model.network import DEFAULT_H, t_reset_for
from cpg.search.ga import THESIS_POPULATION


#: A frequency needs at least this many simulation steps per period (a half-centre burst
#: of each neuron needs several steps; below this the measured frequency is the step's).
MIN_STEPS_PER_PERIOD = 20
#: The thesis' stage GAs and the half-centre (IFA2, t_reset = 11/(24 f)) are meant for the
#: walking range; below this a stage window (2 periods) is longer than any run needs.
MIN_FREQUENCY_HZ = 0.01
#: Largest number of cells (members x steps x neurons) one simulation call may allocate,
#: as a fraction of the machine's memory (raster 1 byte per cell, traces 16).
MEMORY_FRACTION = 0.5
#: Bytes per neuron and step of a run that keeps its traces: the raster's uint8 and v, g in float64.
TRACE_BYTES_PER_NEURON_STEP = 1 + 8 + 8
#: Neurons the size checks count for the largest networks (estimates from above): a Canonical
#: application network and the combined human controller.
CANONICAL_NEURONS = 14
HUMAN_COMBINED_NEURONS = 20


def validate_config(config: Mapping[str, Any], schema_path: str | Path = DEFAULT_SCHEMA,
                    source: str | Sources = DEFAULT_CONFIG) -> None:
    """Schema and cross-field check; raise `UserError` naming the first (deepest-path) problem."""
    validate_schema(config, schema_path, source)
    cross_check(config, source)


def load_config(path: str | Path, schema_path: str | Path = DEFAULT_SCHEMA) -> dict[str, Any]:
    """Read and check one config file."""
    config = read_config(path)
    validate_config(config, schema_path, source=str(path))
    return config


def check_pipeline_config(default_path: str | Path = DEFAULT_CONFIG, configfiles: Iterable[str | Path] = (),
                          overrides: Mapping[str, Any] | None = None,
                          schema_path: str | Path = DEFAULT_SCHEMA) -> dict[str, Any]:
    """The config Snakemake runs with (`cpg.io.config.read_layers`), checked. Returns the merged config."""
    merged, sources = read_layers(default_path, configfiles, overrides)
    validate_config(merged, schema_path, sources)
    check_data_files(merged, sources)
    check_human_start(merged, sources)
    return merged


def _steps(duration_s: float, h: float) -> int:
    return int(math.floor(duration_s / h + 1e-9)) + 1


def cross_check(config: Mapping[str, Any], source: str | Sources = DEFAULT_CONFIG) -> None:
    """What the schema cannot say; assumes the config already matches the schema."""
    src = source

    def fail(path: Sequence[Any], message: str) -> UserError:
        return config_error(src, list(path), message)

    for path, value in _walk(config, []):
        if isinstance(value, float) and not math.isfinite(value):
            raise fail(path, f"{value!r} is not a finite number")
    memory = memory_bytes()

    def fits(path: Sequence[Any], cells: float, what: str, bytes_per_cell: float = 1.0) -> None:
        need = cells * bytes_per_cell
        if need > MEMORY_FRACTION * memory:
            raise fail(path, f"{what} needs about {need / 2**30:.3g} GiB, more than half of this machine's "
                             f"{memory / 2**30:.3g} GiB")

    # the stage GAs step with stage1.h_s; the half-centre, canonical and human networks with the
    # network default (DEFAULT_H, 2 ms)
    h_stage = float(config["stage1"]["h_s"])
    h = DEFAULT_H

    def frequency(path: Sequence[Any], f: float, h: float = h) -> None:
        f_max = 1.0 / (MIN_STEPS_PER_PERIOD * h)
        if f > f_max:
            raise fail(path, f"{f!r} Hz is too fast for the {h * 1000:g} ms step: a period needs at least "
                             f"{MIN_STEPS_PER_PERIOD} steps, so at most {f_max:g} Hz")
        if f < MIN_FREQUENCY_HZ:
            raise fail(path, f"{f!r} Hz is below {MIN_FREQUENCY_HZ} Hz: a 2-period window would be "
                             f"{2 / f:.3g} s long")
        t_reset = t_reset_for(f)
        if t_reset < h:
            raise fail(path, f"{f!r} Hz gives the half-centre's t_reset = 11/(24 f) = {t_reset:.3g} s, "
                             f"shorter than one {h:g} s step")

    def cutoff(path: Sequence[Any], fc: float, step: float = h) -> None:
        limit = 1.0 / (2.0 * step)
        if fc >= limit:
            raise fail(path, f"cut-off {fc!r} Hz is not below the Nyquist frequency {limit:g} Hz of the "
                             f"{step * 1000:g} ms step")

    def ordered_bounds(section: str) -> None:
        for gene, (lo, hi) in config[section]["bounds"].items():
            if not lo <= hi:
                raise fail([section, "bounds", gene], f"[{lo!r}, {hi!r}]: lower bound above upper bound")

    def window(path: Sequence[Any], start: float, end: float, what: str) -> None:
        if not start < end:
            raise fail(path, f"{what}: {start!r} s must come before {end!r} s")

    # steps, durations and windows
    hc = config["half_centre"]
    rk4 = hc["rk4"]
    if _steps(rk4["t_end_s"], rk4["h"]) < 4:
        raise fail(["half_centre", "rk4", "t_end_s"], f"{rk4['t_end_s']!r} s is fewer than 4 steps of h = {rk4['h']!r} s")
    sn = hc["single_neuron"]
    window(["half_centre", "single_neuron", "t_on_s"], sn["t_on_s"], sn["t_off_s"], "the input must switch on before it switches off")
    if sn["t_off_s"] > sn["duration_s"]:
        raise fail(["half_centre", "single_neuron", "t_off_s"], f"{sn['t_off_s']!r} s is after the run's end "
                   f"(duration_s = {sn['duration_s']!r} s)")
    t07 = hc["table07"]
    if t07["figure_s"] > t07["duration_s"]:
        raise fail(["half_centre", "table07", "figure_s"], f"{t07['figure_s']!r} s is longer than the run "
                   f"(duration_s = {t07['duration_s']!r} s)")
    ends = hc["nsga2"]["window_ends_s"]
    window(["half_centre", "nsga2", "window_ends_s"], ends[0], ends[1], "the first window must end before the second")
    for key in ("table04", "table07", "single_neuron"):
        d = hc[key]["duration_s"]
        if _steps(d, h) < MIN_STEPS_PER_PERIOD:
            raise fail(["half_centre", key, "duration_s"], f"{d!r} s is fewer than {MIN_STEPS_PER_PERIOD} steps")
        fits(["half_centre", key, "duration_s"], _steps(d, h) * 2 * TRACE_BYTES_PER_NEURON_STEP,
             f"a {d!r} s run with traces")
    ordered_bounds("stage1")
    ordered_bounds("stage2")

    # frequencies
    grid = list(config["stage1"]["frequencies_hz"]) + list(config["stage1"]["extra_frequencies_hz"])
    for key in ("frequencies_hz", "extra_frequencies_hz"):
        for i, f in enumerate(config["stage1"][key]):
            frequency(["stage1", key, i], f, h_stage)
    for name, sweep in config["stage2"]["sweeps"].items():
        fs = sweep["frequencies_hz"]
        if fs == "stage1":
            continue
        for i, f in enumerate(fs):
            frequency(["stage2", "sweeps", name, "frequencies_hz", i], f, h_stage)
            if not any(abs(f - g) < 1e-9 for g in grid):
                raise fail(["stage2", "sweeps", name, "frequencies_hz", i],
                           f"{f!r} Hz has no stage-1 oscillator: add it to stage1.extra_frequencies_hz")
    for section in ("stage1", "stage2"):
        pop = config[section]["ga"].get("population", THESIS_POPULATION)
        slowest = min(grid) if section == "stage1" else min(
            [g for s in config["stage2"]["sweeps"].values()
             for g in (grid if s["frequencies_hz"] == "stage1" else s["frequencies_hz"])])
        fits([section, "ga", "population"], pop * _steps(2.0 / slowest, h_stage) * 3,
             f"a population of {pop} over the {slowest:g} Hz window (2 periods)")
    can = config["canonical"]
    for i, f in enumerate(can["frequencies_hz"]):
        frequency(["canonical", "frequencies_hz", i], f)
        periods = can["settle_periods"] + max(can["output_periods"], can["check_periods"])
        fits(["canonical", "frequencies_hz", i], _steps(periods / f, h) * CANONICAL_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
             f"{periods} periods at {f:g} Hz")
    fc2 = can["filter_tuning"]["fc2_hz"]
    if not fc2["min"] <= fc2["max"]:
        raise fail(["canonical", "filter_tuning", "fc2_hz", "min"], f"{fc2['min']!r} Hz is above max = {fc2['max']!r} Hz")
    candidates = (fc2["max"] - fc2["min"]) / fc2["step"] + 1
    if candidates > 10_000:
        raise fail(["canonical", "filter_tuning", "fc2_hz", "step"], f"{fc2['step']!r} Hz gives {candidates:.3g} "
                   "candidates (at most 10000)")
    cutoff(["canonical", "filter_tuning", "fc2_hz", "max"], fc2["max"])
    for key in ("fc1", "fc2"):
        cutoff(["canonical", "network_filter", key], can["network_filter"][key])
        cutoff(["canonical", "filter_demo", key], can["filter_demo"][key])
    fd = can["filter_demo"]
    window(["canonical", "filter_demo", "settle_s"], fd["settle_s"], fd["duration_s"], "settling must end before the run does")
    cutoff(["canonical", "filter_demo", "psd_band_max_hz"], fd["psd_band_max_hz"])

    # recordings and the gait cycle
    periods = config["recording"]["periods"]
    slowest = min(grid + list(can["frequencies_hz"]))
    fits(["recording", "periods"], _steps(periods / slowest, h) * CANONICAL_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
         f"{periods!r} recorded periods at {slowest:g} Hz")
    n = config["gait"]["samples_per_cycle"]
    fits(["gait", "samples_per_cycle"], n * 8 * 12, f"{n} samples per cycle")
    if n > 1_000_000:
        raise fail(["gait", "samples_per_cycle"], f"{n} samples per cycle is more than 1000000")

    # the human controller: its frequency, its oscillator, its samples
    hu = config["human"]
    f = hu["frequency_hz"]
    frequency(["human", "frequency_hz"], f)
    if hu["hco"] == "table07" and abs(f - 1.5) > 1e-9:
        raise fail(["human", "frequency_hz"], f"{f!r} Hz, but hco: table07 is the thesis' 1.5 Hz oscillator; "
                   "use hco: stage1 for other frequencies")
    if hu["hco"] == "stage1" and not any(abs(f - g) < 1e-9 for g in grid):
        raise fail(["human", "frequency_hz"], f"{f!r} Hz has no stage-1 oscillator (hco: stage1): add it to "
                   "stage1.extra_frequencies_hz")
    spacing = hu["sample_spacing_s"]
    if spacing < h:
        raise fail(["human", "sample_spacing_s"], f"{spacing!r} s is shorter than the {h:g} s step")
    if round(1.0 / (f * spacing)) < 4:
        raise fail(["human", "sample_spacing_s"], f"{spacing!r} s gives fewer than 4 samples per {1 / f:g} s period")
    tick = config["controller"]["servo_tick_s"]
    if tick < h or abs(tick / h - round(tick / h)) > 1e-9:
        raise fail(["controller", "servo_tick_s"], f"{tick!r} s is not a whole number of {h:g} s steps")
    fits(["human", "combined", "periods"],
         _steps(hu["combined"]["periods"] / f, h) * HUMAN_COMBINED_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
         f"{hu['combined']['periods']} periods at {f:g} Hz")
    _check_firmware(config, fail, h)
    _check_physics(config, fail)
    _check_hardware(config, fail)


def _check_hardware(config: Mapping[str, Any], fail) -> None:
    """What `cpg hw calibrate` refuses of the sweep: ordered ranges, a settling shorter than a hold of a tick or more."""
    sweep = config["hardware"]["sweep"]
    for key in ("hip_deg", "knee_deg"):
        lo, hi = sweep[key]
        if not lo < hi:
            raise fail(["hardware", "sweep", key], f"[{lo!r}, {hi!r}]: the lower end must be below the upper")
    if sweep["hold_s"] < 0.02:
        raise fail(["hardware", "sweep", "hold_s"], f"{sweep['hold_s']!r} s is shorter than one 20 ms servo tick")
    if not sweep["settle_s"] < sweep["hold_s"]:
        raise fail(["hardware", "sweep", "settle_s"], f"{sweep['settle_s']!r} s is not shorter than each hold "
                   f"(hold_s = {sweep['hold_s']!r} s): no reading would count")
    _check_canonical_frequencies(config, fail)


#: A firmware range or equivalence run may take at most this many neuron updates (the export's own
#: limit, `cpg.firmware.export.MAX_RANGE_RUN_UPDATES`), counted for the largest controller exported:
#: the combined human controller (`HUMAN_COMBINED_NEURONS`) or a Canonical application one (`CANONICAL_NEURONS`).
FIRMWARE_MAX_UPDATES = 3e7


def _check_firmware(config: Mapping[str, Any], fail, h: float) -> None:
    """The export's range run and the C-vs-Python equivalence run: long enough for a period, short enough to run."""
    fw = config["firmware"]
    exported = ([config["human"]["frequency_hz"]] if fw["controllers"]["human"] else []) + \
        (list(config["canonical"]["frequencies_hz"]) if fw["controllers"]["canonical"] else [])
    neurons = HUMAN_COMBINED_NEURONS if fw["controllers"]["human"] else CANONICAL_NEURONS
    for key in ("range_run_s", "equivalence_s"):
        seconds = fw[key]
        updates = seconds / h * neurons
        if updates > FIRMWARE_MAX_UPDATES:
            raise fail(["firmware", key], f"{seconds!r} s is {updates:.3g} neuron updates of a {neurons}-neuron "
                       f"controller, more than the {FIRMWARE_MAX_UPDATES:.0e} the export allows (at most "
                       f"{FIRMWARE_MAX_UPDATES / neurons * h:g} s)")
        if exported and seconds < 1.0 / min(exported):
            raise fail(["firmware", key], f"{seconds!r} s is shorter than one period of the slowest exported "
                       f"controller ({min(exported):g} Hz: {1.0 / min(exported):g} s); the ranges would miss "
                       "part of its cycle")
    if fw["plot_s"] > fw["equivalence_s"]:
        raise fail(["firmware", "plot_s"], f"{fw['plot_s']!r} s is longer than the equivalence run it plots "
                   f"(equivalence_s = {fw['equivalence_s']!r} s)")


def _check_physics(config: Mapping[str, Any], fail) -> None:
    """The physics settings' own validation (`PhysicsSettings`), and a steady window after the settling."""
    from cpg.physics.model import PhysicsSettings

    ph = config["physics"]
    try:
        PhysicsSettings.from_config({**ph["model"], "supply_v": ph["supply_v"]})
    except UserError as exc:
        text = str(exc)
        for prefix in ("physics.model.", "physics: "):
            text = text.removeprefix(prefix)
        key = next((k for k in ph["model"] if text.startswith(f"{k} ")), None)
        raise fail(["physics", "model"] + ([key] if key else []), text[len(key) + 1:] if key else text) from None
    # every physics run measures after the settling: it must leave something to measure
    runs = [["physics", "validation", "duration_s"], ["physics", "validation", "knee_fault", "duration_s"],
            ["physics", "sensitivity", "duration_s"], ["physics", "search", "duration_s"]]
    for path in runs:
        node: Any = config
        for part in path:
            node = node.get(part) if isinstance(node, Mapping) else None
        if isinstance(node, (int, float)) and not ph["settle_s"] < node:
            raise fail(["physics", "settle_s"], f"{ph['settle_s']!r} s is not shorter than the run it settles "
                       f"({'.'.join(path)} = {node!r} s): nothing would be left to measure")

def _csv_frequencies(path: str) -> set[float] | None:
    """The `frequency_hz` values of a data table (None if the file is not there yet)."""
    import csv

    if not Path(path).is_file():
        return None
    with open(path, newline="", encoding="utf-8") as fh:
        return {round(float(row["frequency_hz"]), 9) for row in csv.DictReader(fh) if row.get("frequency_hz")}


def _check_canonical_frequencies(config: Mapping[str, Any], fail) -> None:
    """Every Canonical frequency has its stage-1 row, its stage-2 row and table15's filters.

    Otherwise the application job would fail after the GA stages ("no row for 1.3 Hz")."""
    ca = config["canonical"]
    needs: list[tuple[str, set[float] | None]] = [("the filters table canonical.filters_table",
                                                   _csv_frequencies(ca["filters_table"]))]
    if ca["source"] == "thesis":
        needs += [("canonical.thesis_stage1_table", _csv_frequencies(ca["thesis_stage1_table"])),
                  ("canonical.thesis_stage2_table", _csv_frequencies(ca["thesis_stage2_table"]))]
    else:
        grid = {round(float(f), 9) for f in config["stage1"]["frequencies_hz"]}
        needs.append(("the stage-1 grid stage1.frequencies_hz (results/stage1/frequency_table.csv)", grid))
        sweep = config["stage2"]["sweeps"].get(Path(ca["stage2_table"]).stem)
        if sweep is not None:
            freqs = sweep["frequencies_hz"]
            needs.append((f"stage-2 sweep stage2.sweeps.{Path(ca['stage2_table']).stem}",
                          grid if freqs == "stage1" else {round(float(f), 9) for f in freqs}))
    for where, available in needs:
        if available is None:
            continue
        missing = [f for f in ca["frequencies_hz"] if round(float(f), 9) not in available]
        if missing:
            raise fail(["canonical", "frequencies_hz"],
                       f"{', '.join(f'{f:g}' for f in missing)} Hz not in {where} "
                       f"(it has {', '.join(f'{f:g}' for f in sorted(available))} Hz)")


def check_human_start(config: Mapping[str, Any], source: str | Sources = DEFAULT_CONFIG) -> None:
    """The human GA's start filter (`human.initial_genes`) must lie in its search space, 0 < fc < 1/(2h)
    (`cpg.protocols.human.evolve.gene_bounds`): the job would refuse it after reading the gait cycle.
    Read with the plain table reader: the human modules' import (numba) would cost every dry run 0.9 s."""
    from cpg.io.tables import read_records, record_number

    hu = config["human"]
    path = Path(hu["initial_genes"])
    if not path.is_file():
        return  # made by an earlier job, or missing: Snakemake says so
    nyquist = 1.0 / (2.0 * DEFAULT_H)
    for line, rec in read_records(path, ["parameter"]):
        if rec.get("parameter") in ("fc1_hz", "fc2_hz") and hu["initial_column"] in rec:
            fc = record_number(path, line, rec, hu["initial_column"])
            if not 0 < fc < nyquist:
                origin = source if isinstance(source, str) else source.of(["human", "initial_genes"])
                raise UserError(f"{path}: row {line}, column {hu['initial_column']!r}: {rec['parameter']} = {fc!r} Hz is "
                                f"outside the GA's search space (0, {nyquist:g}) Hz, below the {DEFAULT_H:g} s step's "
                                f"Nyquist frequency (named by {origin}: human.initial_genes)")
