"""Sample accounting on constructed streams whose answer is known by construction: missing ticks
(link losses told from firmware overruns), duplicates, counter wraps, resets; the journal's
torn-last-line rule; a run that never started; a run cut short; a gap with no gap event.
No robot: the samples are made here and fed to the same code a run uses."""

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.hardware import protocol as p
from cpg.hardware.compare import compare_runs, format_comparison
from cpg.hardware.journal import Journal, read_journal
from cpg.hardware.plan import Plan
from cpg.hardware.session import (CAUSE_LINK, CAUSE_OVERRUN, TICK_MODULUS, SampleTracker, _collect, _write_plan,
                                  finalise, run_session)

ANGLES = (0.0, 150.0, 0.0, 150.0)


def sample(tick: int, overruns: int = 0, run_tick: int | None = None, state: int = p.STATE_TABLE) -> p.Sample:
    adc = tuple(int(round(p.ADC_CENTRE + (a - p.NEUTRAL_DEG[k]) * p.ADC_MAX / p.ADC_SPAN_DEG)) for k, a in enumerate(ANGLES))
    return p.Sample(tick, tick if run_tick is None else run_tick, state, p.REASON_RUNNING, overruns, 100, adc,
                    (1500,) * 4, tuple(int(a * 100) for a in ANGLES), 0)


def ack(tick: int, overruns: int = 0) -> p.Ack:
    return p.Ack(p.START, 0, p.STATE_TABLE, p.REASON_RUNNING, tick, overruns, 0)


def test_missing_ticks_are_link_losses_unless_the_overrun_counter_says_otherwise():
    t = SampleTracker()
    t.started(ack(100, overruns=7))
    assert t.add(sample(101, 7)) == []
    gaps = t.add(sample(105, 7))  # 102, 103, 104 missing, no overrun: the link lost them
    assert [(g.tick, g.lost, g.cause) for g in gaps] == [(105, 3, CAUSE_LINK)]
    gaps = t.add(sample(108, 9))  # 106, 107 missing, the firmware counted 2 overruns: it skipped them
    assert [(g.tick, g.lost, g.cause) for g in gaps] == [(108, 2, CAUSE_OVERRUN)]
    gaps = t.add(sample(112, 10))  # 3 missing, 1 overrun: one skipped, two lost on the link
    assert [(g.lost, g.cause) for g in gaps] == [(1, CAUSE_OVERRUN), (2, CAUSE_LINK)]
    assert (t.received, t.lost, t.lost_overrun, t.gaps, t.overruns) == (4, 8, 3, 3, 3)


def test_overruns_without_missing_samples_are_counted_but_lose_nothing():
    t = SampleTracker()
    t.started(ack(0))
    t.add(sample(1, 0))
    assert t.add(sample(2, 2)) == []  # late ticks that were still sent
    assert (t.lost, t.overruns) == (0, 2)


def test_decimated_stream_counts_missing_in_units_of_its_step():
    t = SampleTracker(decimation=2)
    t.started(ack(10))
    t.add(sample(12))
    assert [(g.lost, g.cause) for g in t.add(sample(18))] == [(2, CAUSE_LINK)]  # 14 and 16 missing


def test_counter_wraps_are_steps_forward_not_resets():
    t = SampleTracker()
    t.started(ack(TICK_MODULUS - 3, overruns=65534))
    t.add(sample(TICK_MODULUS - 2, 65534))
    nxt = sample(1, 1)  # ticks 2**32 - 1 and 0 missing; the u16 overrun counter went 65534 -> 1: 3 overruns
    assert not t.goes_back(nxt)
    gaps = t.add(nxt)
    assert [(g.lost, g.cause) for g in gaps] == [(2, CAUSE_OVERRUN)]
    assert (t.wraps, t.overruns, t.lost) == (1, 3, 2)


def test_duplicates_are_counted_and_not_kept_and_a_tick_going_back_is_a_reset():
    t = SampleTracker()
    t.started(ack(0))
    t.add(sample(1))
    t.add(sample(2))
    assert t.is_duplicate(sample(2)) and t.add(sample(2)) == []
    assert (t.received, t.duplicates, t.lost) == (2, 1, 0)
    assert t.goes_back(sample(1)) and t.goes_back(sample(0))
    with pytest.raises(ValueError):
        t.add(sample(1))


class FakeLink:
    """What `run_session` and `_collect` use of a `Link`, fed with constructed frames."""

    disconnected = False

    class stats:
        bad_frames = retries = 0

    def __init__(self, samples=(), refuse_upload: str | None = None):
        self.samples = list(samples)
        self.refuse_upload = refuse_upload

    def handshake(self):
        raise UserError(self.refuse_upload)

    def command(self, kind, body=b""):
        return p.Ack(kind, 0, p.STATE_IDLE, p.REASON_HOST_STOP, 5, 0, 0)

    def drain_samples(self):
        out, self.samples = [(0.02 * s.tick, s) for s in self.samples], []
        return out

    def drain_events(self):
        return []


def _journalled_run(tmp_path, samples, stop_detail="duration", start_tick=0):
    """A run journal as `run_session` writes it, from constructed samples, then its recordings."""
    journal = Journal(tmp_path)
    tracker = SampleTracker()
    tracker.started(ack(start_tick))
    journal.event(0.0, start_tick, "start", 0, "table")
    reason = _collect(FakeLink(samples), journal, tracker, start_tick)
    journal.event(9.0, tracker.last.tick, "stop", 0, stop_detail)
    journal.event(9.0, 0, "end", tracker.received, "")
    journal.close()
    rows = max(s.tick for s in samples) + 10
    _write_plan(Plan("table", "constructed", np.tile(ANGLES, (rows, 1)), cyclic=False), tmp_path, rows)
    finalise(tmp_path)
    return tracker, reason


def test_journal_marks_link_losses_overruns_and_duplicates_and_compare_counts_them(tmp_path):
    ticks = [1, 2, 3, 6, 7, 7, 8, 11, 12]  # 4, 5 lost on the link; 7 twice; 9, 10 skipped (2 overruns)
    overruns = {11: 2, 12: 2}
    tracker, reason = _journalled_run(tmp_path, [sample(k, overruns.get(k, 0)) for k in ticks])
    assert reason is None and (tracker.received, tracker.lost, tracker.duplicates) == (8, 4, 1)
    data = read_journal(tmp_path)
    assert list(data.samples["tick"]) == [1, 2, 3, 6, 7, 8, 11, 12]
    assert [(e["tick"], e["count"], e["detail"]) for e in data.gaps()] == [("6", "2", CAUSE_LINK), ("11", "2", CAUSE_OVERRUN)]
    c = compare_runs(tmp_path / "plan.mcap", tmp_path)
    assert (c.samples, c.expected, c.lost, c.gaps, c.lost_unmarked, c.duplicates, c.overruns) == (8, 12, 4, 2, 0, 1, 2)
    assert c.complete and "INCOMPLETE" not in format_comparison(c)


def test_a_tick_counter_going_back_ends_the_run_as_a_reset(tmp_path):
    tracker, reason = _journalled_run(tmp_path, [sample(k) for k in (1, 2, 3, 1, 2)])
    assert "reset" in reason and tracker.reset_seen and tracker.received == 3
    assert [e["kind"] for e in read_journal(tmp_path).events].count("reset") == 1


def test_a_missing_tick_without_a_gap_event_is_still_counted_and_flagged(tmp_path):
    _journalled_run(tmp_path, [sample(k) for k in (1, 2, 3, 5, 6)])
    events = tmp_path / "events.csv"  # remove the gap event the host wrote: a recording that hides it
    events.write_text("".join(line for line in events.read_text().splitlines(True) if ",gap," not in line))
    finalise(tmp_path)
    c = compare_runs(tmp_path / "plan.mcap", tmp_path)
    assert (c.lost, c.gaps, c.lost_unmarked) == (1, 1, 1)
    assert "1 missing sample(s) carry no gap event" in format_comparison(c)


def test_a_run_cut_short_is_flagged_incomplete_with_its_reason(tmp_path):
    _journalled_run(tmp_path, [sample(k) for k in range(1, 20)], stop_detail="link lost")
    from cpg.record import read_mcap

    meta = read_mcap(tmp_path / "run.mcap").metadata
    assert meta["complete"] == "false" and meta["ended"] == "link lost"
    c = compare_runs(tmp_path / "plan.mcap", tmp_path)
    assert not c.complete and c.lost == 0
    assert "INCOMPLETE run: 19 ticks" in format_comparison(c) and "link lost" in format_comparison(c)


def test_a_run_refused_during_upload_records_nothing_from_an_earlier_stream(tmp_path):
    link = FakeLink([sample(k, state=p.STATE_IDLE) for k in range(40, 60)], refuse_upload="table too long")
    plan = Plan("table", "constructed", np.tile(ANGLES, (3, 1)), cyclic=True)
    outcome = run_session(link, plan, 1.0, tmp_path)
    assert outcome.files == [] and outcome.error == "table too long" and outcome.samples == 0
    assert not (tmp_path / "run.mcap").exists() and len(read_journal(tmp_path)) == 0
    with pytest.raises(UserError, match="the run never started"):
        finalise(tmp_path)


def test_journal_drops_only_a_torn_last_line(tmp_path):
    _journalled_run(tmp_path, [sample(k) for k in range(1, 6)])
    path = tmp_path / "samples.csv"
    good = path.read_bytes()
    path.write_bytes(good + good.splitlines(True)[-1][:20])  # a last line cut mid-write, no line end
    data = read_journal(tmp_path)
    assert len(data) == 5 and data.truncated_lines == 1
    lines = good.splitlines(True)
    path.write_bytes(b"".join(lines[:3] + [b"garbage,1,2\r\n"] + lines[3:]))  # damage inside the file
    with pytest.raises(UserError, match=r"samples.csv: line 4: unreadable sample .*damaged"):
        read_journal(tmp_path)
    path.write_bytes(b"".join(lines[:2] + [b"\xff\xfe,1\r\n"] + lines[2:]))
    with pytest.raises(UserError, match=r"line 3: unreadable sample \(not UTF-8 CSV\)"):
        read_journal(tmp_path)


def test_compare_refuses_a_plan_and_a_run_of_different_controllers(tmp_path):
    import json

    from cpg.record import Recorder, run_metadata

    (tmp_path / "run.json").write_text(json.dumps({"mode": "cpg", "plan": "a.yaml", "plan_sha256": "a" * 64,
                                                   "duration_s": 0.4}))
    _journalled_run(tmp_path, [sample(k) for k in range(1, 20)])
    k = np.arange(30)
    for name, digest in (("same", "a" * 64), ("other", "b" * 64)):
        with Recorder(tmp_path / f"{name}.mcap", None, source="sim",
                      metadata=run_metadata("angles", extra={"controller_sha256": digest})) as rec:
            rec.log_joint_angles(k * 0.02, {j: np.full(30, a) for j, a in zip(p.JOINTS, ANGLES)})
    assert compare_runs(tmp_path / "same.mcap", tmp_path).planned == 20
    assert compare_runs(tmp_path / "plan.mcap", tmp_path).samples == 19  # its own plan: same sha256
    with pytest.raises(UserError, match="a plan and a run of different controllers"):
        compare_runs(tmp_path / "other.mcap", tmp_path)


def test_late_samples_are_counted_by_their_arrival_against_the_tick_clock(tmp_path):
    """Samples 5, 6 and 12 arrive 100 ms (5 ticks) behind their schedule; the others on time."""
    _journalled_run(tmp_path, [sample(k) for k in range(1, 30)])
    path = tmp_path / "samples.csv"
    lines = path.read_text().splitlines(True)
    late_ticks = {5, 6, 12}
    out = [lines[0]]
    for line in lines[1:]:
        cells = line.split(",")
        if int(cells[1]) in late_ticks:
            cells[0] = f"{float(cells[0]) + 0.1:.6f}"
        out.append(",".join(cells))
    path.write_text("".join(out))
    c = compare_runs(tmp_path / "plan.mcap", tmp_path)
    assert c.late == len(late_ticks) and c.lost == 0
