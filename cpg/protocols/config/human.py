"""The human-like controller's config check (thesis 15.2, 16.4; `cpg.protocols.human`): its frequency and the
oscillator that gives it, its samples, its combined run's size, and its GA's start filter inside the search space;
and the controller's servo tick (`controller.servo_tick_s`), a whole number of network steps."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from cpg.errors import UserError
from cpg.io.config import DEFAULT_CONFIG, Sources
from cpg.model.network import DEFAULT_H
from cpg.model.topologies import THESIS_TABLES_HZ
from cpg.protocols.config.checks import HUMAN_COMBINED_NEURONS, TRACE_BYTES_PER_NEURON_STEP, Checks, stage1_grid, steps

#: The thesis' table07 half-centre oscillates at 1.5 Hz (human.hco: table07).
TABLE07_FREQUENCY_HZ = THESIS_TABLES_HZ
#: Fewest human samples per period the fitness compares (human.sample_spacing_s).
MIN_SAMPLES_PER_PERIOD = 4


def check(config: Mapping[str, Any], c: Checks) -> None:
    h = c.h
    hu = config["human"]
    f = hu["frequency_hz"]
    c.frequency(["human", "frequency_hz"], f)
    if hu["hco"] == "table07" and abs(f - TABLE07_FREQUENCY_HZ) > 1e-9:
        raise c.fail(["human", "frequency_hz"], f"{f!r} Hz, but hco: table07 is the thesis' 1.5 Hz oscillator; "
                     "use hco: stage1 for other frequencies")
    if hu["hco"] == "stage1" and not any(abs(f - g) < 1e-9 for g in stage1_grid(config)):
        raise c.fail(["human", "frequency_hz"], f"{f!r} Hz has no stage-1 oscillator (hco: stage1): add it to "
                     "stage1.extra_frequencies_hz")
    spacing = hu["sample_spacing_s"]
    if spacing < h:
        raise c.fail(["human", "sample_spacing_s"], f"{spacing!r} s is shorter than the {h:g} s step")
    if round(1.0 / (f * spacing)) < MIN_SAMPLES_PER_PERIOD:
        raise c.fail(["human", "sample_spacing_s"], f"{spacing!r} s gives fewer than 4 samples per {1 / f:g} s period")
    check_servo_tick(config, c)
    c.fits(["human", "combined", "periods"],
           steps(hu["combined"]["periods"] / f, h) * HUMAN_COMBINED_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
           f"{hu['combined']['periods']} periods at {f:g} Hz")


def check_servo_tick(config: Mapping[str, Any], c: Checks) -> None:
    """The controllers' servo tick: a whole number of network steps (every controller the pipeline writes)."""
    h = c.h
    tick = config["controller"]["servo_tick_s"]
    if tick < h or abs(tick / h - round(tick / h)) > 1e-9:
        raise c.fail(["controller", "servo_tick_s"], f"{tick!r} s is not a whole number of {h:g} s steps")


def check_start(config: Mapping[str, Any], source: str | Sources = DEFAULT_CONFIG) -> None:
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
