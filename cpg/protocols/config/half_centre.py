"""The half-centre stage's config check (thesis chapters 7-10; `cpg.protocols.half_centre_runs`): steps, windows
inside their runs, runs that fit in memory."""

from __future__ import annotations

from typing import Any, Mapping

from cpg.protocols.config.checks import HALF_CENTRE_NEURONS, MIN_STEPS_PER_PERIOD, TRACE_BYTES_PER_NEURON_STEP, Checks, steps


def check(config: Mapping[str, Any], c: Checks) -> None:
    hc = config["half_centre"]
    rk4 = hc["rk4"]
    if steps(rk4["t_end_s"], rk4["h"]) < 4:
        raise c.fail(["half_centre", "rk4", "t_end_s"], f"{rk4['t_end_s']!r} s is fewer than 4 steps of h = {rk4['h']!r} s")
    sn = hc["single_neuron"]
    c.window(["half_centre", "single_neuron", "t_on_s"], sn["t_on_s"], sn["t_off_s"], "the input must switch on before it switches off")
    if sn["t_off_s"] > sn["duration_s"]:
        raise c.fail(["half_centre", "single_neuron", "t_off_s"], f"{sn['t_off_s']!r} s is after the run's end "
                     f"(duration_s = {sn['duration_s']!r} s)")
    t07 = hc["table07"]
    if t07["figure_s"] > t07["duration_s"]:
        raise c.fail(["half_centre", "table07", "figure_s"], f"{t07['figure_s']!r} s is longer than the run "
                     f"(duration_s = {t07['duration_s']!r} s)")
    ends = hc["nsga2"]["window_ends_s"]
    c.window(["half_centre", "nsga2", "window_ends_s"], ends[0], ends[1], "the first window must end before the second")
    for key in ("table04", "table07", "single_neuron"):
        d = hc[key]["duration_s"]
        if steps(d, c.h) < MIN_STEPS_PER_PERIOD:
            raise c.fail(["half_centre", key, "duration_s"], f"{d!r} s is fewer than {MIN_STEPS_PER_PERIOD} steps")
        c.fits(["half_centre", key, "duration_s"], steps(d, c.h) * HALF_CENTRE_NEURONS * TRACE_BYTES_PER_NEURON_STEP,
               f"a {d!r} s run with traces")
