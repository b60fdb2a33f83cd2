"""Faults a robot has (issue 23 item 5), each injected into the virtual RedBot on the physics plant and
detected: a stuck foot switch, a noisy and a disconnected potentiometer, a stalled servo (the host's
FaultMonitor, from the SAMPLEs) and a brown-out (the chip reboots; the host sees BOOT). Each run ends with
STOP (legs straightened) and the fault is an event in the journal and on /hardware/faults in the MCAP.

The monitor's bounds are physical (cpg.hardware.faults.MonitorSettings); the constructed streams below
check each detector against a case whose answer is known, and a fault-free run on the plant must raise none.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.hardware import protocol as p
from cpg.hardware.fault_runs import default_faults, fault_suite
from cpg.hardware.faults import FAULT_CODES, FaultMonitor, RobotFault
from cpg.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
CLOSED = ROOT / "tests" / "data" / "firmware" / "human_closed_loop_controller.yaml"
ONSET_S = 0.6
#: the longest each detector may take after the onset: its own window plus a tick or two of the link (the noise
#: is random: 3 jumps in 25 ticks come on average after ~20 ticks at 30 counts; 2 s is a bound, not a measurement)
LATENCY_S = {"stuck_switch": 3.0 + 0.2, "noisy_pot": 2.0, "disconnected_pot": 0.1, "stalled_servo": 1.5, "brownout": 0.2}


def sample(k, adc=(512, 512, 512, 512), cmd_cdeg=(0, 13500, 0, 13500), switches=0):
    return p.Sample(k, k, p.STATE_CPG, p.REASON_RUNNING, 0, 0, tuple(adc), (1500,) * 4, tuple(cmd_cdeg), 0, switches)


def test_monitor_detectors_on_constructed_streams():
    m = FaultMonitor()
    assert all(m.check(sample(k)) is None for k in range(200))  # a still robot at its neutral pose: nothing
    m = FaultMonitor()
    found = [m.check(sample(k, adc=(512, 512, 1023 if k >= 10 else 512, 512))) for k in range(20)]
    assert found.index(next(f for f in found if f)) == 12 and found[12][0] == "disconnected_pot"  # 3 ticks at the rail
    m = FaultMonitor()
    jumps = [m.check(sample(k, adc=(512 + (62 if k % 2 else 0), 512, 512, 512))) for k in range(10)]
    assert jumps[3][0] == "noisy_pot" and jumps[2] is None  # the third jump beyond 61 counts
    m = FaultMonitor()
    still = [m.check(sample(k, adc=(512 + 50 * (k % 2), 512, 512, 512))) for k in range(50)]
    assert not any(still)  # 50 counts a tick: as fast as a servo moves, not noise
    m = FaultMonitor()
    stall = [m.check(sample(k, cmd_cdeg=(0, 13500 + 3100, 0, 13500))) for k in range(40)]
    assert stall.index(next(f for f in stall if f)) == 25 and stall[25][0] == "stalled_servo"  # 31 deg off for 0.5 s
    m = FaultMonitor()
    stepping = [m.check(sample(k, switches=1 | (2 if (k // 20) % 2 else 0))) for k in range(200)]
    first = stepping.index(next(f for f in stepping if f))
    assert first == 150 and stepping[first][0] == "stuck_switch" and "left_foot switch closed" in stepping[first][1]
    m = FaultMonitor()
    assert not any(m.check(sample(k, switches=1)) for k in range(300))  # both feet still: standing, not stuck


def test_a_bad_fault_is_refused():
    with pytest.raises(UserError, match="faults are"):
        RobotFault("gremlin")
    with pytest.raises(UserError, match="unknown"):
        RobotFault("noisy_pot", joint="tail")


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("faults")
    return out, {r.fault: r for r in fault_suite(CLOSED, default_faults(ONSET_S), 4.5, out)}


def test_the_fault_free_run_raises_no_fault(suite):
    out, _ = suite
    events = pd.read_csv(out / "none" / "events.csv")
    assert not (events.kind == "fault").any() and events[events.kind == "stop"].detail.iloc[0] == "duration"


@pytest.mark.parametrize("kind", list(LATENCY_S))
def test_each_fault_is_detected_recorded_and_ends_in_the_safe_state(suite, kind):
    from cpg.record import read_mcap

    out, results = suite
    r = results[kind]
    assert r.detected and r.detected_as == kind, r
    assert 0 <= r.latency_s <= LATENCY_S[kind], r
    assert ("fault detected" in r.ended) if kind != "brownout" else ("firmware reset" in r.ended)
    rec = read_mcap(out / kind / "run.mcap")
    assert list(rec.scalars["/hardware/faults"].values["fault"]) == [FAULT_CODES[kind]]
    if kind != "stalled_servo":  # a knee without torque cannot be straightened (docs/hardware.md, "Faults")
        assert r.end_state == "legs straightened", r
    plant = pd.read_csv(out / kind / "plant.csv")
    home = np.array(p.HOME_DEG)
    pulses = plant[[f"pulse_us_{j}" for j in p.JOINTS]].to_numpy()[-1]
    assert np.array_equal([p.pulse_to_deg(float(v), j) for j, v in enumerate(pulses)], home)  # STOP commanded home
