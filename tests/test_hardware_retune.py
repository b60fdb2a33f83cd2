"""On-line re-tuning over the link (protocol v3, issue 23 item 3): SET_DRIVE and LOAD_PARAMS.

The firmware carries two parameter sets, the Canonical gaits at 1 Hz and 1.5 Hz (copies of
results/canonical/application/{1,1.5}hz.yaml, the same 16-neuron topology); LOAD_PARAMS asks for a set
while the CPG runs and the chip switches after the tick whose left hip command rises through the middle
of its range (the period boundary, firmware/virtual/core_link.c). Oracle: each set's commands after a
switch are the numba reference of that controller started from its own boundary state
(`at_period_boundary`), and the gait's period (upward crossings of the left hip) is that controller's.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cpg.hardware import protocol as p
from cpg.hardware.journal import read_journal
from cpg.hardware.link import Link, LinkError, open_port
from cpg.hardware.plan import load_controller_plan
from cpg.hardware.session import parse_retune, run_session
from cpg.hardware.virtual import VirtualRobot, at_period_boundary, period_boundary, set_id
from cpg.model.controller import load_controller
from cpg.sim.backends import make_instance
from cpg.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
SLOW = ROOT / "tests" / "data" / "hardware" / "canonical_1hz_controller.yaml"
FAST = ROOT / "tests" / "data" / "hardware" / "canonical_1p5hz_controller.yaml"


@pytest.fixture(scope="module")
def robot():
    with VirtualRobot("host", controller=SLOW, param_sets=(FAST,)) as r:
        yield r


def test_load_params_switches_the_gait_at_a_period_boundary_and_back(robot, tmp_path):
    ids = [set_id(SLOW), set_id(FAST)]
    with Link(open_port(robot.port)) as link:
        outcome = run_session(link, load_controller_plan(SLOW, 7.0), 7.0, tmp_path / "run", record=True, set_ids=ids,
                              retune=parse_retune("1.0:params=1,4.0:params=0", 2))
    assert outcome.ended == "duration" and outcome.lost == 0 and outcome.error is None, outcome
    data = read_journal(tmp_path / "run")
    applied = [e for e in data.events if e["kind"] == "params_applied"]
    assert [int(e["count"]) for e in applied] == [1, 0]
    first = [int(e["detail"].rsplit(" ", 1)[1]) for e in applied]
    s = data.samples
    running = s["state"] == p.STATE_CPG
    run_tick = np.asarray(s["run_tick"])[running]
    hip = np.asarray(s["command_cdeg_left_hip"])[running]
    assert np.array_equal(run_tick, np.arange(len(run_tick)))
    assert 50 <= first[0] <= 50 + 55 and 200 <= first[1] <= 200 + 40  # within a period of the request
    for k, (ctl_path, start, end) in enumerate([(FAST, first[0], first[1]), (SLOW, first[1], len(hip))]):
        ctl = load_controller(ctl_path)
        cross, _ = period_boundary(load_controller(SLOW if k == 0 else FAST))
        assert hip[start - 2] < cross <= hip[start - 1]  # the old set's boundary tick was the last it commanded
        ref = make_instance(at_period_boundary(ctl), "numba").run(end - start).commands_deg
        chip = np.stack([np.asarray(s[f"command_cdeg_{j}"])[running][start:end] for j in p.JOINTS], axis=1) / 100.0
        cols = [ctl.joint_names.index(j) for j in p.JOINTS]
        assert np.max(np.abs(chip - ref[:, cols])) <= 1.0
    from cpg.record import read_mcap

    rec = read_mcap(tmp_path / "run" / "run.mcap")
    assert "/hardware/params_applied" in rec.scalars and "/hardware/retune" in rec.scalars


def test_period_is_each_sets_own(robot):
    """The two sets are two gaits: their left hip periods (reference) are 1/1 Hz and 1/1.5 Hz."""
    for path, hz in ((SLOW, 1.0), (FAST, 1.5)):
        cmd = make_instance(load_controller(path), "numba").run(500).commands_deg[:, 0]
        mid = (cmd.max() + cmd.min()) / 2
        up = np.flatnonzero((cmd[:-1] < mid) & (mid <= cmd[1:]))
        assert abs(np.median(np.diff(up)) * 0.02 - 1 / hz) <= 0.04


@pytest.mark.parametrize("msg, body, code", [
    (p.LOAD_PARAMS, p.load_params_body(2, 0), 9),              # no set 2
    (p.LOAD_PARAMS, p.load_params_body(1, 12345), 14),         # set 1 is another controller
    (p.LOAD_PARAMS, b"\x01\x00\x00", 2),                       # malformed
    (p.SET_DRIVE, p.set_drive_body(1000.5), 9),                # out of range
    (p.SET_DRIVE, b"\x00\x00", 2),                             # malformed
])
def test_retuning_commands_are_refused_with_a_reason(robot, msg, body, code):
    with Link(open_port(robot.port)) as link:
        link.handshake()
        with pytest.raises(LinkError, match=p.ERROR_NAMES[code].split(" (")[0]):
            link.command(msg, body, retries=0)
        link.command(p.SET_DRIVE, p.set_drive_body(2.5))  # a good one is acked
        link.command(p.LOAD_PARAMS, p.load_params_body(1, set_id(FAST)))
        link.command(p.LOAD_PARAMS, p.load_params_body(0, set_id(SLOW)))


def test_a_v2_session_does_not_know_the_v3_commands(robot):
    with Link(open_port(robot.port)) as link:
        link.command(p.HELLO, p.hello_body(2))
        with pytest.raises(LinkError, match="unknown message type"):
            link.command(p.SET_DRIVE, p.set_drive_body(1.0), retries=0)


@pytest.mark.parametrize("text, message", [
    ("1:params=2", "parameter sets are 0 .. 1"), ("x", "is not T:drive=X"), ("-1:drive=1", "finite time >= 0"),
    ("1:drive=5000", r"within \+-1000"), ("1:speed=2", "the kind is drive or params"),
])
def test_a_bad_schedule_is_refused_in_one_line(text, message):
    with pytest.raises(UserError, match=message):
        parse_retune(text, 2)


@pytest.mark.parametrize("extra, message", [
    (["--mode", "table", "t.csv", "--retune", "1:params=1"], "need --mode cpg"),
    (["--mode", "cpg", str(SLOW), "--retune", "1:params=1"], "parameter sets are 0 .. 0"),
    (["--mode", "cpg", str(SLOW), "--param-set", str(FAST), "--retune", "1:params=2"], "parameter sets are 0 .. 1"),
])
def test_cli_retune_options_are_checked_before_any_output(extra, message, tmp_path, capsys):
    from cpg.cli import main

    out = tmp_path / "out"
    assert main(["hw", "run", "--port", "virtual", "--duration", "1", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and not out.exists()


def test_retune_pieces_cut_a_journal_at_each_switch(tmp_path):
    """A constructed journal: 1 Hz (50 ticks a period) until run tick 200, then 2 Hz (25 ticks): the pieces say so."""
    from cpg.hardware.journal import EVENT_COLUMNS, SAMPLE_COLUMNS
    from cpg.hardware.retune import retune_pieces

    k = np.arange(400)
    hip = np.where(k < 200, 20 * np.sin(2 * np.pi * k / 50), 20 * np.sin(2 * np.pi * (k - 200) / 25))
    adc = np.round(512 + hip * p.ADC_MAX / p.ADC_SPAN_DEG).astype(int)
    rows = [[0.1 * i, 10 + i, i, p.STATE_CPG, p.REASON_RUNNING, 0, 0, a, 512, 512, 512, 1500, 1500, 1500, 1500,
             int(round(100 * h)), 13500, 0, 13500, 0, 0] for i, (a, h) in enumerate(zip(adc, hip))]
    pd.DataFrame(rows, columns=SAMPLE_COLUMNS).to_csv(tmp_path / "samples.csv", index=False)
    pd.DataFrame([[0.0, 9, "start", 0, "cpg"], [4.0, 210, "params_applied", 1, "parameter set 1 from run tick 200"]],
                 columns=EVENT_COLUMNS).to_csv(tmp_path / "events.csv", index=False)
    pieces = retune_pieces(tmp_path)
    assert [x["param_set"] for x in pieces] == [0, 1]
    assert pieces[0]["to_s"] == pieces[1]["from_s"] == 4.0
    assert pieces[0]["measured_period_s"] == pieces[0]["commanded_period_s"] == 1.0
    assert pieces[1]["measured_period_s"] == pieces[1]["commanded_period_s"] == 0.5
