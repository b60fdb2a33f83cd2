"""The fixed-point firmware computes the same commands on every target over two whole gait periods.

tests/test_firmware.py compares host, Cortex-M3 (QEMU) and AVR (simavr) over 12 ticks, a third
of a 1.5 Hz cycle: a difference that shows only in some phase of the cycle (a burst's peak, a
filter's largest swing, a clamped command) would pass. Here every target runs two full periods of
the controller's own oscillation, measured on the Python reference's CPG1 spikes, and must give the
host's Q16 commands exactly (the bench's checksum over every command) and the same spike count.
"""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.firmware import build, export
from cpg.model.controller import load_controller
from cpg.sim.backends import make_instance

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "firmware"
CONTROLLERS = {"human": DATA / "human_combined_controller.yaml", "half_centre": DATA / "half_centre_controller.yaml"}


def _two_periods_in_ticks(ctl) -> int:
    """Ticks covering two whole periods of the half-centre (a burst onset: a CPG1 spike after a CPG2 spike)."""
    run = make_instance(ctl, backend="reference").run(600)
    c1, c2 = ctl.network.index("CPG1"), ctl.network.index("CPG2")
    onsets, previous = [], None
    for k, i in zip(*np.nonzero(run.raster[:, [c1, c2]])):
        if i == 0 and previous != 0:
            onsets.append(k)
        previous = i
    assert len(onsets) >= 3, onsets
    period = float(np.median(np.diff(onsets))) * ctl.network.h
    return math.ceil(2 * period / ctl.servo_tick_s) + 1


@pytest.fixture(scope="module", params=sorted(CONTROLLERS))
def exported(request, tmp_path_factory):
    ctl = load_controller(CONTROLLERS[request.param])
    ticks = _two_periods_in_ticks(ctl)
    d = tmp_path_factory.mktemp(f"fw_{request.param}")
    export(ctl, "fixed", d, source=CONTROLLERS[request.param], range_duration_s=20.0)
    for target in ("host", "cortex-m3", "avr"):
        build.make(d, target, BENCH_TICKS=ticks)
    return request.param, ctl, d, ticks


def test_every_target_computes_the_hosts_commands_over_two_periods(exported, tmp_path):
    name, ctl, d, ticks = exported
    assert ticks * ctl.servo_tick_s > 2 * 0.66  # at least two 1.5 Hz periods (the half-centre's are longer)
    build.run_host(d, ticks, tmp_path / "angles.csv", tmp_path / "spikes.csv")
    angles, spikes = pd.read_csv(tmp_path / "angles.csv"), pd.read_csv(tmp_path / "spikes.csv")
    assert len(angles) == ticks and len(spikes) > 0
    q16 = np.round(angles[[c for c in angles.columns if c.endswith("_deg")]].to_numpy() * 65536).astype(np.int64)
    # the commands swing over the two periods: a constant run would make equality trivial
    assert (q16.max(axis=0) - q16.min(axis=0) > 5 * 65536).all(), name
    expected = build.host_checksum(q16)
    for result in (build.run_cortex_m3(d), build.run_avr(d)):
        assert result.ticks == ticks, result.target
        assert result.checksum == expected, result.target
        assert result.spikes == len(spikes), result.target
        assert result.saturations == 0, result.target  # stock controllers: never (tests/test_firmware_saturation.py)


def test_a_second_make_has_nothing_to_redo_and_a_changed_source_does(exported):
    """`make -q` exits 0 only when the target is up to date; the program is not rebuilt."""
    _, _, d, ticks = exported
    exe = d / "build" / "host" / "cpg_host"
    before = exe.stat().st_mtime_ns
    assert subprocess.run(["make", "-s", "-C", str(d), "host"], check=True).returncode == 0
    assert exe.stat().st_mtime_ns == before
    assert subprocess.run(["make", "-q", "-C", str(d), "host"]).returncode == 0
    source = sorted(d.glob("**/*.c"))[0]
    stat = source.stat()
    os.utime(source, ns=(stat.st_atime_ns, max(stat.st_mtime_ns, before) + 10**9))
    assert subprocess.run(["make", "-q", "-C", str(d), "host"]).returncode != 0  # the check can fail
