"""The serial link end to end on the virtual RedBot (host build on a pty; one run under QEMU):
handshake, table playback, the on-chip CPG, the watchdog, every injected fault, calibration."""

import contextlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.errors import UserError
from cpg.hardware import protocol as p
from cpg.hardware.calibrate import SweepSettings, calibrate
from cpg.hardware.compare import compare_runs, format_comparison
from cpg.hardware.faults import FaultyPort
from cpg.hardware.journal import read_journal
from cpg.hardware.link import Link, LinkError, open_port
from cpg.hardware.plan import load_plan, load_table
from cpg.hardware.servo_model import simulate_adc
from cpg.hardware.session import finalise, run_session
from cpg.hardware.virtual import ServoSettings, VirtualRobot
from cpg.record import read_mcap
from child_process import interruptible_child

REPO = Path(__file__).resolve().parents[1]
CONTROLLER = REPO / "tests" / "data" / "firmware" / "human_combined_controller.yaml"


@pytest.fixture(scope="module")
def table(tmp_path_factory) -> Path:
    """A 33-row gait-like table (one 0.66 s period), like results/human/playback_table.csv."""
    tick = np.arange(33)
    phase = 2 * np.pi * tick / 33
    path = tmp_path_factory.mktemp("plan") / "table.csv"
    pd.DataFrame({"tick": tick, "left_hip_deg": 20 * np.sin(phase), "left_knee_deg": 150 + 25 * np.cos(phase),
                  "right_hip_deg": -20 * np.sin(phase), "right_knee_deg": 150 - 25 * np.cos(phase)}).to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def robot():
    with VirtualRobot("host") as r:
        yield r


def _robot_state(port: str) -> p.Ack:
    """What the robot says about itself now (a fresh connection, as an operator would check)."""
    with Link(open_port(port)) as link:
        return link.command(p.HEARTBEAT)


def _sent_during_run(faulty: FaultyPort, out: Path) -> set[int]:
    data = read_journal(out)
    start = int(next(e for e in data.events if e["kind"] == "start")["tick"])
    last = int(data.samples["tick"].max())
    return {t for t in faulty.counts.sent_sample_ticks if start < t <= last}


def test_table_playback_commands_the_table_and_ends_stopped(robot, table, tmp_path):
    plan = load_table(table)
    with Link(open_port(robot.port)) as link:
        outcome = run_session(link, plan, 2.0, tmp_path, record=True)
    assert outcome.ended == "duration" and outcome.robot_stopped and outcome.error is None
    meta = read_mcap(tmp_path / "run.mcap").metadata
    assert (meta["complete"], meta["ended"], meta["planned_duration_s"]) == ("true", "duration", "2.0")
    s = read_journal(tmp_path).samples
    n_samples = len(s["tick"])
    assert outcome.lost == 0 and np.sum(s["state"] == p.STATE_TABLE) == pytest.approx(100, abs=3)  # 2 s at 50 Hz
    assert np.all(np.diff(s["tick"]) == 1)
    assert s["state"][-1] == p.STATE_IDLE and s["reason"][-1] == p.REASON_HOST_STOP
    s = {k: v[s["state"] == p.STATE_TABLE] for k, v in s.items()}
    assert np.all(s["run_tick"] == np.arange(len(s["tick"])))
    want = plan.table_cdeg()[s["run_tick"] % 33]
    assert np.array_equal(np.stack([s[f"command_cdeg_{j}"] for j in p.JOINTS], axis=1), want)
    # pulse widths follow docs/protocol.md: 1500 us at the neutral angle, 10 us per degree
    expected_us = np.rint(p.PULSE_CENTRE_US + (want / 100.0 - np.array(p.NEUTRAL_DEG)) * p.PULSE_US_PER_DEG)
    got_us = np.stack([s[f"pulse_us_{j}"] for j in p.JOINTS], axis=1)
    assert np.max(np.abs(got_us - expected_us)) <= 1
    rec = read_mcap(tmp_path / "run.mcap")
    assert rec.source == "hardware" and len(rec.joints.t) == n_samples
    assert read_mcap(tmp_path / "plan.mcap").joints is not None
    assert _robot_state(robot.port).state == p.STATE_IDLE


def test_adc_follows_the_python_servo_model(robot, table, tmp_path):
    """The C servo model (slew from table01, lag, ADC) against the independent Python one."""
    with Link(open_port(robot.port)) as link:
        run_session(link, load_table(table), 1.5, tmp_path, record=False)
    s = read_journal(tmp_path).samples
    running = int(np.sum(s["state"] == p.STATE_TABLE))  # STOP changes the pulse mid-tick: compare before it
    assert running > 60
    s = {k: v[:running] for k, v in s.items()}
    adc = np.stack([s[f"adc_{j}"] for j in p.JOINTS], axis=1)
    pulses = np.stack([s[f"pulse_us_{j}"] for j in p.JOINTS], axis=1)
    model = simulate_adc(pulses, ServoSettings().constants(), start_adc=adc[0])
    err_deg = (adc[5:] - model[5:]) * (p.ADC_SPAN_DEG / p.ADC_MAX)
    # the host build advances its servos by the real time between ticks (ms jitter): close, not exact
    assert np.sqrt(np.mean(err_deg ** 2)) < 1.0
    # the knees' table swing (25 deg in 0.1 s) is under their slew limit; measured lags the command
    assert np.abs(err_deg).max() < 4.0


def test_version_handshake_refuses_a_mismatch():
    with VirtualRobot("host", announce_version=4) as other:
        with Link(open_port(other.port)) as link:
            with pytest.raises(LinkError, match=r"firmware speaks protocol version 4, this host speaks 1 \.\. 3"):
                link.handshake()
            # a robot that never completed the handshake does not move
            with pytest.raises(LinkError, match="no version handshake"):
                link.command(p.START, p.start_body(p.MODE_TABLE))


def test_robot_refuses_bad_commands(robot):
    with Link(open_port(robot.port)) as link:
        link.handshake()
        link.command(p.TABLE_BEGIN, p.table_begin_body(4))
        with pytest.raises(LinkError, match="empty or incomplete table"):
            link.command(p.START, p.start_body(p.MODE_TABLE))
        with pytest.raises(LinkError, match="bad table offset"):
            link.command(p.TABLE_CHUNK, p.table_chunk_body(2, [[0, 18000, 0, 18000]]))
        with pytest.raises(LinkError, match="bad length"):
            link.command(p.STOP, b"\x01")
        with pytest.raises(LinkError, match="unknown message type"):
            link.command(0x55)
        with pytest.raises(LinkError, match="mode not available"):  # this build has no on-chip CPG
            link.command(p.START, p.start_body(p.MODE_CPG))


def _heartbeat_ticks(link: Link) -> list[int]:
    """The robot tick of every acknowledged HEARTBEAT on `link` (filled as the session runs)."""
    ticks, command = [], link.command

    def spy(msg_type, body=b"", **kwargs):
        ack = command(msg_type, body, **kwargs)
        if msg_type == p.HEARTBEAT:
            ticks.append(ack.tick)
        return ack

    link.command = spy
    return ticks


def test_watchdog_stops_a_robot_whose_host_stalls(robot, table, tmp_path):
    with Link(open_port(robot.port)) as link:
        beats = _heartbeat_ticks(link)
        outcome = run_session(link, load_table(table), 3.0, tmp_path, stall=(0.6, 1.5), record=True)
    assert outcome.ended.startswith("robot stopped itself") and "watchdog" in outcome.ended
    data = read_journal(tmp_path)
    watchdog = [e for e in data.events if e["kind"] == "watchdog"]
    assert len(watchdog) == 1 and int(watchdog[0]["count"]) == p.WATCHDOG_TICKS
    s = data.samples
    stopped = np.flatnonzero(s["state"] == p.STATE_IDLE)
    assert len(stopped) and s["reason"][stopped[0]] == p.REASON_WATCHDOG
    # WATCHDOG_TICKS (0.5 s) of robot ticks after the last heartbeat it acknowledged, it straightened its legs
    # (hips 0, knees 180) at once: counted in the robot's own ticks, whatever the host's clock did meanwhile
    assert beats and s["tick"][stopped[0]] - beats[-1] in (p.WATCHDOG_TICKS, p.WATCHDOG_TICKS + 1)
    cmd = np.array([s[f"command_cdeg_{j}"][stopped[0]] for j in p.JOINTS])
    assert np.array_equal(cmd, np.array(p.HOME_DEG) * 100)
    assert read_mcap(tmp_path / "run.mcap").joints is not None


def test_byte_faults_every_lost_sample_is_detected(robot, table, tmp_path):
    with Link(faulty := FaultyPort(open_port(robot.port), seed=11, drop=0.003, flip=0.003, garbage=0.05)) as link:
        outcome = run_session(link, load_table(table), 2.5, tmp_path, record=True)
    c = faulty.counts
    assert outcome.ended == "duration" and outcome.robot_stopped
    assert c.dropped_bytes > 0 and c.flipped_bits > 0 and c.garbage_bursts > 0 and c.damaged_frames_to_host > 0
    data = read_journal(tmp_path)
    start = int(next(e for e in data.events if e["kind"] == "start")["tick"])
    received = set(data.samples["tick"].tolist())
    run_ticks = set(range(start + 1, max(received) + 1))
    sent = {t for t in c.sent_sample_ticks if t in run_ticks}  # the oracle: what the robot really sent
    link_lost = sum(int(g["count"]) for g in data.gaps() if g["detail"] == "link")
    skipped = sum(int(g["count"]) for g in data.gaps() if g["detail"] == "firmware overrun")
    assert len(sent - received) > 0
    assert received <= sent
    # every tick of the run without a sample is flagged, and flagged for the right reason
    assert link_lost + skipped == len(run_ticks - received) == outcome.lost
    assert link_lost == len(sent - received) and skipped == len(run_ticks - sent)
    # each gap sits right after the last sample that arrived before it
    ticks = sorted(received)
    for g in data.gaps():
        end = int(g["tick"])
        assert end in received
        before = ticks[ticks.index(end) - 1] if ticks.index(end) else start
        lost_here = sum(int(h["count"]) for h in data.gaps() if int(h["tick"]) == end)
        assert end - before - 1 == lost_here
    # the recording holds what arrived and nothing in between (no interpolation)
    rec = read_mcap(tmp_path / "run.mcap")
    assert len(rec.joints.t) == len(received)
    assert int(rec.scalars["/hardware/gaps"].values["lost_samples"].sum()) == outcome.lost


def test_disconnect_mid_run_records_what_arrived_and_robot_stops(robot, table, tmp_path):
    with Link(faulty := FaultyPort(open_port(robot.port), disconnect_after_s=1.0)) as link:
        outcome = run_session(link, load_table(table), 3.0, tmp_path, record=True)
    assert outcome.ended == "link lost" and not outcome.robot_stopped
    assert "serial port lost" in outcome.error and "disconnected" in outcome.error
    time.sleep(0.7)  # the robot's watchdog: 0.5 s
    ack = _robot_state(robot.port)
    assert ack.state == p.STATE_IDLE and ack.reason == p.REASON_WATCHDOG
    # the recording holds exactly the run's samples the robot sent before the cable was pulled (the
    # port's own decoding of the clean stream), whenever that was on the host's clock
    data = read_journal(tmp_path)
    start = int(next(e for e in data.events if e["kind"] == "start")["tick"])
    sent = [t for t in faulty.counts.sent_sample_ticks if t > start]
    assert len(sent) > 0 and data.samples["tick"].tolist() == sent
    rec = read_mcap(tmp_path / "run.mcap")
    np.testing.assert_allclose(rec.joints.t, data.samples["run_tick"] * 0.02)
    # the recording says the run was cut short, and why; the comparison reports it
    assert rec.metadata["complete"] == "false" and rec.metadata["ended"].startswith("link lost")
    c = compare_runs(tmp_path / "plan.mcap", tmp_path)
    assert not c.complete and c.planned == 150 and c.expected < 150
    assert f"INCOMPLETE run: {c.expected} ticks of the 150 planned; it ended: link lost" in format_comparison(c)


@pytest.mark.parametrize("target", ["host", "m3"])
def test_firmware_reset_mid_run_is_detected(robot, target, table, tmp_path):
    """Host build: its firmware reboots (SIGUSR1); QEMU: the whole board resets (monitor system_reset)."""
    with contextlib.ExitStack() as stack:
        if target == "m3":
            robot = stack.enter_context(VirtualRobot("m3"))
        fired = []

        def reset_at_one_second(t):
            if t > 1.0 and not fired:
                journalled = pd.read_csv(tmp_path / "samples.csv")["run_tick"]  # flushed before on_tick
                robot.reset()
                fired.append(int(journalled.max()))

        with Link(open_port(robot.port)) as link:
            outcome = run_session(link, load_table(table), 3.0, tmp_path, on_tick=reset_at_one_second, record=True)
        assert outcome.ended.startswith("firmware reset mid-run") and outcome.robot_stopped
        data = read_journal(tmp_path)
        assert [e["kind"] for e in data.events].count("reset") == 1
        assert np.all(np.diff(data.samples["tick"]) > 0)  # nothing of the new boot is mixed in
        # the run's samples end at the reset: all that arrived before it are kept, and the run stopped there,
        # long before its 3 s (150 ticks)
        assert fired and fired[0] <= data.samples["run_tick"].max() < 150
        assert _robot_state(robot.port).state == p.STATE_IDLE
        assert read_mcap(tmp_path / "run.mcap").joints is not None


def test_full_disk_stops_the_robot_first(robot, table, tmp_path):
    tmp_path.joinpath("samples.csv").symlink_to("/dev/full")  # every write: ENOSPC
    with Link(open_port(robot.port)) as link:
        outcome = run_session(link, load_table(table), 2.0, tmp_path, record=True)
    assert outcome.robot_stopped and outcome.ended == "host error"
    assert "No space left on device" in outcome.error
    assert _robot_state(robot.port).state == p.STATE_IDLE


def wait_for_samples(out: Path, timeout_s: float = 20.0) -> None:
    """Until the running host has journalled a few samples (or `timeout_s` passed)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        time.sleep(0.2)
        if (out / "samples.csv").exists() and (out / "samples.csv").stat().st_size > 3000:
            break


def test_killed_host_leaves_a_readable_journal_and_a_stopped_robot(robot, table, tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "cpg.cli", "hw", "run", "--port", robot.port, "--mode", "table", str(table),
           "--duration", "10", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=REPO)
    wait_for_samples(out)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(0.7)
    ack = _robot_state(robot.port)
    assert ack.state == p.STATE_IDLE and ack.reason == p.REASON_WATCHDOG
    files = finalise(out)
    rec = read_mcap(out / "run.mcap")
    assert len(rec.joints.t) == len(read_journal(out)) > 10
    assert str(out / "run.rrd") in files


def test_ctrl_c_stops_the_robot_first_then_writes_the_recordings(robot, table, tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "cpg.cli", "hw", "run", "--port", robot.port, "--mode", "table", str(table),
           "--duration", "10", "--out", str(out)]
    with interruptible_child(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=REPO, text=True) as proc:
        wait_for_samples(out)
        proc.send_signal(signal.SIGINT)
        stdout, _ = proc.communicate(timeout=30)
    assert proc.returncode == 1 and "interrupted (Ctrl-C)" in stdout and "robot stopped;" in stdout
    ack = _robot_state(robot.port)
    assert ack.state == p.STATE_IDLE and ack.reason == p.REASON_HOST_STOP  # told to stop, not left to its watchdog
    s = read_journal(out).samples
    assert s["state"][-1] == p.STATE_IDLE and len(read_mcap(out / "run.mcap").joints.t) == len(s["tick"])


def test_calibration_recovers_an_injected_error_within_one_degree(tmp_path):
    injected = ServoSettings(calibration_gain={"right_hip": 1.06}, calibration_offset_deg={"left_knee": 20.0, "right_hip": -3.0})
    sweep = SweepSettings(levels=4, hold_s=0.3, settle_s=0.2)
    with VirtualRobot("host", injected) as r:
        result = calibrate(lambda: Link(open_port(r.port)), tmp_path, sweep)
    fit = result["joints"]
    assert fit["left_knee"]["offset_deg"] == pytest.approx(20.0, abs=0.5)
    assert fit["right_hip"]["gain"] == pytest.approx(1.06, abs=0.01)
    assert result["error_before_deg"]["left_knee"] > 19
    assert max(result["error_after_deg"].values()) < 1.0
    assert (tmp_path / "calibration.yaml").exists() and "CAL_GAIN_Q16" in (tmp_path / "calibration.h").read_text()


def test_on_chip_cpg_on_cortex_m3_under_qemu_matches_the_host_simulation(tmp_path):
    """CPG mode on the QEMU robot: the fixed-point core's commands against the reference backend."""
    plan = load_plan(CONTROLLER, "cpg", 2.0)
    with VirtualRobot("m3", controller=CONTROLLER) as r:
        with Link(open_port(r.port)) as link:
            outcome = run_session(link, plan, 2.0, tmp_path, record=False)
            assert link.hello.has_cpg and link.hello.neurons == len(plan.neuron_names)
    assert outcome.ended == "duration" and outcome.robot_stopped and outcome.lost == 0
    s = read_journal(tmp_path).samples
    running = s["state"] == p.STATE_CPG
    s = {k: v[running] for k, v in s.items()}
    cmd = np.stack([s[f"command_cdeg_{j}"] for j in p.JOINTS], axis=1) / 100.0
    assert len(cmd) > 60
    assert np.abs(cmd - plan.planned_deg(s["run_tick"])).max() < 0.5
    assert np.any(s["spikes"] != 0)
    # in emulated time every tick is exactly 20 ms: the C servo model equals the Python one, count for count
    pulses = np.stack([s[f"pulse_us_{j}"] for j in p.JOINTS], axis=1)
    adc = np.stack([s[f"adc_{j}"] for j in p.JOINTS], axis=1)
    assert np.array_equal(adc, simulate_adc(pulses, ServoSettings().constants()))


def test_bad_plans_are_one_line_errors(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("tick,left_hip_deg\n0,1\n")
    with pytest.raises(UserError, match="missing column .left_knee_deg."):
        load_table(bad)
    with pytest.raises(UserError, match="table mode replays a playback table CSV"):
        load_plan(CONTROLLER, "table", 1.0)
