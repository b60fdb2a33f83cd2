"""The physics plant behind the link: the host-build firmware (unchanged C core) ticking on the plant's clock.

Oracle: `Simulator.run` of the pulses the firmware really output (the plant's log), as the angles
they stand for (docs/protocol.md): through the link with no added delay the physics trajectory is
the same, bit for bit; and the ADC the firmware reported in each SAMPLE is the count the plant
read from that trajectory.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.hardware import protocol as p
from cpg.hardware.journal import read_journal
from cpg.hardware.link import Link, open_port
from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings
from cpg.hardware.plan import load_table
from cpg.hardware.session import run_session
from cpg.hardware.virtual import VirtualRobot
from cpg.physics import Commands, Simulator
from cpg.robot import load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sim():
    return Simulator(load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv"),
                     load_servos(ROOT / "data" / "thesis" / "table01_servos.csv"))


@pytest.mark.parametrize("target", ["host", "m3"])
def test_table_run_through_the_link_is_simulator_run_of_its_pulses(sim, tmp_path, target):
    """The same on the host build and on the Cortex-M3 under QEMU (the plant on UART1)."""
    tick = np.arange(33)
    phase = 2 * np.pi * tick / 33
    table = tmp_path / "table.csv"
    pd.DataFrame({"tick": tick, "left_hip_deg": 20 * np.sin(phase), "left_knee_deg": 150 + 25 * np.cos(phase),
                  "right_hip_deg": -20 * np.sin(phase), "right_knee_deg": 150 - 25 * np.cos(phase)}).to_csv(table, index=False)
    plant = PhysicsPlant(sim, SensorSettings(adc_noise_counts=0.0))
    with VirtualRobot(target, plant="physics", physics_plant=plant) as robot:
        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_table(table), 2.0, tmp_path / "run", record=False)
        loop = robot.plant_loop
        loop.close()
        assert loop.error is None
        log = {k: np.array(v) for k, v in loop.log.items()}
    assert outcome.ended == "duration" and outcome.lost == 0
    pulses = log["pulse_us"]
    assert len(np.unique(pulses, axis=0)) > 20  # the table moved the legs
    angles = np.array([[p.pulse_to_deg(float(v), j) for j, v in enumerate(row)] for row in pulses])
    state = log["state"]
    s0 = int(np.argmax(state != p.STATE_IDLE))  # the first running tick: run tick 0
    assert s0 > 0 and np.all(state[:s0] == p.STATE_IDLE) and state[s0] == p.STATE_TABLE
    assert state[-1] == p.STATE_IDLE  # logged on after STOP
    # idle before START: straight legs (the plant's start), never stepped: every row the same state
    np.testing.assert_array_equal(angles[:s0], np.tile(p.HOME_DEG, (s0, 1)))
    np.testing.assert_allclose(log["joint_deg"][:s0], np.tile(p.HOME_DEG, (s0, 1)), atol=1e-9)
    assert np.all(log["joint_deg"][:s0] == log["joint_deg"][0]) and np.all(log["hip"][:s0] == log["hip"][0])
    # from START on (the run and the straightening after STOP): Simulator.run of those pulses, from its start
    np.testing.assert_array_equal(angles[s0], load_table(table).table_cdeg()[0] / 100.0)
    traj = sim.run(Commands(angles[s0:], 0.02))
    at = slice(traj.steps_per_tick - 1, None, traj.steps_per_tick)
    np.testing.assert_array_equal(log["joint_deg"][s0:], traj.joint_deg[at])
    # every SAMPLE's ADC is what the plant handed the firmware at the start of that tick
    s = read_journal(tmp_path / "run").samples
    adc = np.stack([s[f"adc_{j}"] for j in p.JOINTS], axis=1)
    sample_pulses = np.stack([s[f"pulse_us_{j}"] for j in p.JOINTS], axis=1)
    running = s["state"] == p.STATE_TABLE
    ticks = s["tick"].astype(np.int64)
    # the firmware's tick counter counts the plant's ticks: one offset maps every sample to its plant tick (its ticks
    # before the plant's first line: under QEMU the board's timer ticks from boot until the plant takes over)
    offsets = [o for o in range(-3, int(ticks.min()) + 1) if ticks.min() - o >= 0 and ticks.max() - o < len(pulses)
               and np.array_equal(adc, log["adc"][ticks - o]) and np.array_equal(sample_pulses[running], pulses[ticks[running] - o])]
    assert len(offsets) == 1, offsets


def _table(tmp_path) -> Path:
    tick = np.arange(33)
    phase = 2 * np.pi * tick / 33
    table = tmp_path / "table.csv"
    pd.DataFrame({"tick": tick, "left_hip_deg": 20 * np.sin(phase), "left_knee_deg": 150 + 25 * np.cos(phase),
                  "right_hip_deg": -20 * np.sin(phase), "right_knee_deg": 150 - 25 * np.cos(phase)}).to_csv(table, index=False)
    return table


def test_v2_samples_carry_the_plants_switches_and_v1_robots_still_run(sim, tmp_path):
    """Protocol v2: each SAMPLE's switch byte is what the plant gave the firmware in that tick, and the
    recording has them (/hardware/switches). A robot that speaks only v2 (before SET_DRIVE and LOAD_PARAMS)
    or only v1 (its SAMPLE has no switch byte) still runs a whole session with this host: the host greets
    it again in its version; a v1 robot's switches are -1."""
    from cpg.record import read_mcap

    for version in (None, 2, 1):
        out = tmp_path / f"run_v{version or p.PROTOCOL_VERSION}"
        plant = PhysicsPlant(sim, SensorSettings(adc_noise_counts=0.0))
        with VirtualRobot("host", plant="physics", physics_plant=plant, announce_version=version) as robot:
            with Link(open_port(robot.port)) as link:
                outcome = run_session(link, load_table(_table(tmp_path)), 1.5, out, record=True)
                agreed = link.hello.version
            robot.plant_loop.close()
            log = {k: np.array(v) for k, v in robot.plant_loop.log.items()}
        assert outcome.ended == "duration" and outcome.lost == 0
        s = read_journal(out).samples
        ticks = s["tick"].astype(np.int64)
        rec = read_mcap(out / "run.mcap")
        if version == 1:
            assert agreed == 1 and np.all(s["switches"] == -1) and "/hardware/switches" not in rec.scalars
            continue
        assert agreed == (version or p.PROTOCOL_VERSION) and p.PROTOCOL_VERSION == 3
        adc = np.stack([s[f"adc_{j}"] for j in p.JOINTS], axis=1)
        offset = [o for o in range(-3, 4) if np.array_equal(adc, log["adc"][ticks - o])]
        assert len(offset) == 1
        np.testing.assert_array_equal(s["switches"], log["switches"][ticks - offset[0]])
        assert len(np.unique(s["switches"])) > 1  # the feet touched and left the floor
        assert "/hardware/switches" in rec.scalars


def test_a_v1_journal_is_still_read(tmp_path):
    """A journal written by a v1 host (no switches column) reads back with switches -1."""
    from cpg.hardware.journal import SAMPLE_COLUMNS_V1

    (tmp_path / "samples.csv").write_text(",".join(SAMPLE_COLUMNS_V1) + "\n"
                                          + "0.5,10,0,1,3,0,120," + ",".join(["512"] * 4 + ["1500"] * 4 + ["0"] * 4) + ",0\n")
    (tmp_path / "events.csv").write_text("host_time_s,tick,kind,count,detail\n")
    s = read_journal(tmp_path).samples
    assert list(s["tick"]) == [10] and list(s["switches"]) == [-1] and list(s["adc_left_knee"]) == [512]


@pytest.mark.parametrize("argv, message", [
    (["hw", "run", "--port", "/dev/ttyUSB0", "--plant", "physics", "--mode", "table", "t.csv", "--duration", "1"],
     "--plant physics is the virtual robot's body"),
    (["hw", "run", "--port", "socket://localhost:1", "--plant", "physics", "--mode", "table", "t.csv", "--duration", "1"],
     "needs --port virtual or qemu, not 'socket://localhost:1'"),
    (["hw", "virtual", "--plant", "physics", "--sensor-delay", "-1"], "--sensor-delay"),
    (["hw", "virtual", "--plant", "physics", "--adc-noise", "nan"], "--adc-noise"),
])
def test_physics_plant_options_are_checked_before_any_output(argv, message, tmp_path, capsys):
    from cpg.cli import main

    out = tmp_path / "out"
    full = argv + (["--out", str(out)] if argv[1] == "run" else [])
    assert main(full) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and not out.exists()


def test_virtual_robot_refuses_an_unknown_plant():
    from cpg.errors import UserError

    with pytest.raises(UserError, match="plant must be servo or physics"):
        VirtualRobot("host", plant="spring")
