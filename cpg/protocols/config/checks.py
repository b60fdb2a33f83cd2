"""The shared vocabulary of the stages' config checks: one `Checks` per config (its sources, this machine's memory,
the network step) with the tests every stage uses (a frequency the step can represent, a cut-off below Nyquist, a
window in order, a run that fits in memory), and the named sizes the memory estimates count."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from cpg.errors import UserError
from cpg.io.config import DEFAULT_CONFIG, MEMORY_FRACTION, Sources, config_error, memory_bytes
from cpg.model.network import DEFAULT_H, TRACE_BYTES_PER_NEURON_STEP, t_reset_for  # noqa: F401 (the size unit, re-exported for the stages)

#: A frequency needs at least this many simulation steps per period (a half-centre burst
#: of each neuron needs several steps; below this the measured frequency is the step's).
MIN_STEPS_PER_PERIOD = 20
#: The thesis' stage GAs and the half-centre (IFA2, t_reset = 11/(24 f)) are meant for the
#: walking range; below this a stage window (2 periods) is longer than any run needs.
MIN_FREQUENCY_HZ = 0.01
#: Neurons the size checks count for the largest networks (estimates from above): a Canonical
#: application network and the combined human controller.
CANONICAL_NEURONS = 14
HUMAN_COMBINED_NEURONS = 20
#: The half-centre stage's runs: CPG1 and CPG2.
HALF_CENTRE_NEURONS = 2
#: A stage GA's batched run counts the stage-2 network's CPG1..CPG3 (stage 1: 2), 1 raster byte per cell.
STAGE_GA_NEURONS = 3
#: Bytes per gait-cycle sample, an estimate from above: 12 float64 columns (the cycle's 6, `cpg.gait.CYCLE_COLUMNS`,
#: and as many working copies while it is resampled).
GAIT_BYTES_PER_SAMPLE = 8 * 12


def steps(duration_s: float, h: float) -> int:
    """Steps of a run of `duration_s` with step `h`, its first included."""
    return int(math.floor(duration_s / h + 1e-9)) + 1


class Checks:
    """A config's checks: each raises the `UserError` that names the bad key's path and where it was set."""

    def __init__(self, source: str | Sources = DEFAULT_CONFIG, h: float = DEFAULT_H) -> None:
        self.source = source
        self.h = h  # the half-centre, Canonical and human networks' step (DEFAULT_H, 2 ms)
        self.memory = memory_bytes()

    def fail(self, path: Sequence[Any], message: str) -> UserError:
        return config_error(self.source, list(path), message)

    def fits(self, path: Sequence[Any], cells: float, what: str, bytes_per_cell: float = 1.0) -> None:
        need = cells * bytes_per_cell
        if need > MEMORY_FRACTION * self.memory:
            raise self.fail(path, f"{what} needs about {need / 2**30:.3g} GiB, more than half of this machine's "
                                  f"{self.memory / 2**30:.3g} GiB")

    def frequency(self, path: Sequence[Any], f: float, h: float | None = None) -> None:
        h = self.h if h is None else h
        f_max = 1.0 / (MIN_STEPS_PER_PERIOD * h)
        if f > f_max:
            raise self.fail(path, f"{f!r} Hz is too fast for the {h * 1000:g} ms step: a period needs at least "
                                  f"{MIN_STEPS_PER_PERIOD} steps, so at most {f_max:g} Hz")
        if f < MIN_FREQUENCY_HZ:
            raise self.fail(path, f"{f!r} Hz is below {MIN_FREQUENCY_HZ} Hz: a 2-period window would be "
                                  f"{2 / f:.3g} s long")
        t_reset = t_reset_for(f)
        if t_reset < h:
            raise self.fail(path, f"{f!r} Hz gives the half-centre's t_reset = 11/(24 f) = {t_reset:.3g} s, "
                                  f"shorter than one {h:g} s step")

    def cutoff(self, path: Sequence[Any], fc: float, step: float | None = None) -> None:
        step = self.h if step is None else step
        limit = 1.0 / (2.0 * step)
        if fc >= limit:
            raise self.fail(path, f"cut-off {fc!r} Hz is not below the Nyquist frequency {limit:g} Hz of the "
                                  f"{step * 1000:g} ms step")

    def ordered_bounds(self, config: Mapping[str, Any], section: str) -> None:
        for gene, (lo, hi) in config[section]["bounds"].items():
            if not lo <= hi:
                raise self.fail([section, "bounds", gene], f"[{lo!r}, {hi!r}]: lower bound above upper bound")

    def window(self, path: Sequence[Any], start: float, end: float, what: str) -> None:
        if not start < end:
            raise self.fail(path, f"{what}: {start!r} s must come before {end!r} s")


def stage1_grid(config: Mapping[str, Any]) -> list[float]:
    """Every frequency stage 1 evolves an oscillator for: the grid and the extra frequencies."""
    return list(config["stage1"]["frequencies_hz"]) + list(config["stage1"]["extra_frequencies_hz"])
