"""One recorded run on the robot: handshake, upload, start, heartbeats, samples, stop, recordings.

`run_session` drives an open `Link`; every sample and event goes to the journal as it
arrives (flushed at each heartbeat), and `finalise` writes the MCAP and .rrd recordings
from the journal, so a run that ends abruptly is recovered with the same code
(`cpg hw finalise DIR`). Whatever ends the run (its duration, Ctrl-C, a lost port, a full
disk, the robot's own watchdog), the robot is told to stop before anything else happens.

Why one module of about 580 lines (issue 25): a run's life (upload, start, heartbeats, samples, re-tuning,
stop, finalise from the journal) is one state machine whose every exit must stop the robot first, and
`finalise` reads the journal `run_session` writes; split, the stop-first rule and the journal format would
be spread over files. The re-tuning helpers (`RetuneStep`, `parse_retune`, `send_retune`) could move out.
"""

from __future__ import annotations

import json
import queue
import time
import uuid
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from cpg.errors import UserError

from . import protocol as p
from .journal import Journal, read_journal
from .link import Link, LinkError
from .plan import TICK_S, Plan

RUN_JSON = "run.json"
PLAN_CSV = "plan.csv"
#: gap causes written in the events' detail column
CAUSE_LINK, CAUSE_OVERRUN = "link", "firmware overrun"
#: table rows per TABLE_CHUNK (the protocol allows up to p.CHUNK_ROWS): short frames survive a noisy line
UPLOAD_ROWS = 8
#: the run lasts round(duration / TICK_S) ticks, counted by the samples' own tick numbers; the wall clock only caps
#: it (a safety net for lost samples, reported as a defect): duration + max(CAP_MIN_S, CAP_FRACTION x duration)
CAP_MIN_S, CAP_FRACTION = 1.0, 0.1
#: after STOP the recording keeps the samples of this many ticks (the robot's own word that it stopped) and no more
AFTER_STOP_TICKS = 3


@dataclass
class Gap:
    tick: int  # the first sample that did arrive after the gap
    lost: int
    cause: str


#: the SAMPLE's tick counter (u32) and overrun counter (u16) wrap around
TICK_MODULUS, OVERRUN_MODULUS = 1 << 32, 1 << 16


class SampleTracker:
    """Accounts for every sample from the tick counter: missing ones (link losses told from firmware
    overruns by the overrun counter), duplicates, and a counter that went backwards (a reset).

    Both counters are compared modulo their width, so a wrap of the u32 tick counter (after
    2.7 years of 20 ms ticks) or of the u16 overrun counter is a step forward, not a reset.
    """

    def __init__(self, decimation: int = 1) -> None:
        self.decimation = decimation
        self.last: p.Sample | None = None
        self._last_tick: int | None = None
        self._last_overruns = 0
        self.received = 0
        self.lost = 0  # samples that never arrived (link + overrun)
        self.lost_overrun = 0  # of which the firmware skipped (its overrun counter says so)
        self.overruns = 0  # every overrun the firmware counted during the run
        self.gaps = 0
        self.duplicates = 0
        self.wraps = 0
        self.reset_seen = False

    def started(self, ack: p.Ack) -> None:
        """START was acknowledged at `ack.tick`: the first sample of the run is the next tick's."""
        self._last_tick, self._last_overruns = ack.tick, ack.overruns

    def step(self, s: p.Sample) -> int | None:
        """Ticks from the last sample (or START) to `s`, modulo the counter; None before START."""
        if self._last_tick is None:
            return None
        return (s.tick - self._last_tick) % TICK_MODULUS

    def goes_back(self, s: p.Sample) -> bool:
        """True if `s` lies before the last sample: the tick counter restarted (a firmware reset)."""
        d = self.step(s)
        return d is not None and d >= TICK_MODULUS // 2

    def is_duplicate(self, s: p.Sample) -> bool:
        return self.last is not None and self.step(s) == 0

    def add(self, s: p.Sample) -> list[Gap]:
        """Account for one sample after START; returns the gaps before it. A duplicate is counted, not kept."""
        d = self.step(s)
        if d == 0 and self.last is not None:
            self.duplicates += 1
            return []
        if d is not None and d >= TICK_MODULUS // 2:
            raise ValueError("a sample from before the last one: check goes_back() first")
        gaps = []
        if d is not None:
            if s.tick < self._last_tick:
                self.wraps += 1
            new_overruns = (s.overruns - self._last_overruns) % OVERRUN_MODULUS
            self.overruns += new_overruns
            missing = d // self.decimation - 1
            if missing > 0:
                overrun = min(missing, new_overruns)
                if overrun:
                    gaps.append(Gap(s.tick, overrun, CAUSE_OVERRUN))
                if missing - overrun:
                    gaps.append(Gap(s.tick, missing - overrun, CAUSE_LINK))
                self.lost += missing
                self.lost_overrun += overrun
                self.gaps += 1
        self.last = s
        self._last_tick, self._last_overruns = s.tick, s.overruns
        self.received += 1
        return gaps


@dataclass
class RunOutcome:
    out_dir: Path
    samples: int
    lost: int
    gaps: int  # runs of consecutive missing samples
    ended: str  # why the run ended
    robot_stopped: bool
    error: str | None = None
    files: list[str] = field(default_factory=list)


def _write_plan(plan: Plan, out_dir: Path, n_ticks: int) -> None:
    plan.write_csv(out_dir / PLAN_CSV, n_ticks)  # the columns of `cpg angles`' angles.csv


def plan_sha256(source: str) -> str:
    """sha256 of the plan's file (table CSV or controller file): what `hw compare` matches runs by."""
    import hashlib

    try:
        return hashlib.sha256(Path(source).read_bytes()).hexdigest()
    except OSError:
        return "none"  # a plan made in code (the calibration sweep)


def run_status(events: list[dict[str, str]]) -> tuple[bool, str]:
    """(complete, why the run ended) from the journal's events: complete only if it ran its duration."""
    stops = [e for e in events if e["kind"] in ("stop", "stop_unconfirmed")]
    ended = stops[-1]["detail"] if stops else "the journal ends without a stop (the host ended abruptly)"
    errors = [e["detail"] for e in events if e["kind"] == "end" and e["detail"]]
    if errors:
        ended += f" ({errors[-1]})"
    return ended == "duration", ended


@dataclass(frozen=True)
class RetuneStep:
    """One on-line re-tuning command (protocol v3): at `at_s` seconds after START (0: before START) set the
    drive input (`kind` "drive", `value` its level) or switch to parameter set `value` (`kind` "params")."""

    at_s: float
    kind: str
    value: float


def parse_retune(text: str, n_sets: int) -> list[RetuneStep]:
    """``T:drive=X`` and ``T:params=K`` items, comma-separated, T in seconds since START (docs/hardware.md)."""
    steps = []
    for item in (x.strip() for x in text.split(",") if x.strip()):
        try:
            at, what = item.split(":", 1)
            kind, value = what.split("=", 1)
            step = RetuneStep(float(at), kind.strip(), float(value))
        except ValueError:
            raise UserError(f"--retune: {item!r} is not T:drive=X or T:params=K") from None
        if not (np.isfinite(step.at_s) and step.at_s >= 0 and np.isfinite(step.value)):
            raise UserError(f"--retune: {item!r}: T must be a finite time >= 0 s and the value finite")
        if step.kind == "drive" and abs(step.value) > p.DRIVE_MAX:
            raise UserError(f"--retune: {item!r}: the drive must lie within +-{p.DRIVE_MAX:g}")
        if step.kind == "params" and not (step.value == int(step.value) and 0 <= step.value < n_sets):
            raise UserError(f"--retune: {item!r}: parameter sets are 0 .. {n_sets - 1} (0: the plan's controller)")
        if step.kind not in ("drive", "params"):
            raise UserError(f"--retune: {item!r}: the kind is drive or params, not {step.kind!r}")
        steps.append(step)
    return sorted(steps, key=lambda s: s.at_s)


def send_retune(link: Link, journal: Journal, step: RetuneStep, set_ids: list[int], now: float) -> None:
    """Send one re-tuning command and journal it (kind retune: count = the set, or the drive in Q16.16)."""
    if step.kind == "drive":
        ack = link.command(p.SET_DRIVE, p.set_drive_body(step.value))
        journal.event(now, ack.tick, "retune", p.drive_q16(step.value), f"drive {step.value:g}")
    else:
        k = int(step.value)
        ack = link.command(p.LOAD_PARAMS, p.load_params_body(k, set_ids[k]))
        journal.event(now, ack.tick, "retune", k, f"parameter set {k} requested")


def upload(link: Link, plan: Plan, calibration: dict | None) -> p.HelloReply:
    """Handshake, stop, calibration, table: everything before START."""
    hello = link.handshake()
    link.command(p.STOP)
    cal = calibration or {}
    for k, joint in enumerate(p.JOINTS):
        entry = cal.get(joint, {})
        link.command(p.SET_PARAM, p.set_param_body(p.param_cal_gain(k), round(float(entry.get("gain", 1.0)) * 65536)))
        link.command(p.SET_PARAM, p.set_param_body(p.param_cal_offset(k), round(float(entry.get("offset_deg", 0.0)) * 100)))
    if plan.mode == "table":
        table = plan.table_cdeg()
        if len(table) > hello.table_capacity:
            raise UserError(f"{plan.source}: {len(table)} rows; the robot's table holds {hello.table_capacity}")
        link.command(p.TABLE_BEGIN, p.table_begin_body(len(table)))
        for offset in range(0, len(table), UPLOAD_ROWS):
            link.command(p.TABLE_CHUNK, p.table_chunk_body(offset, table[offset:offset + UPLOAD_ROWS]))
    elif not hello.has_cpg:
        raise UserError(f"the robot's firmware ({hello.name}) has no on-chip CPG: flash one built with "
                        "`cpg firmware export` (docs/hardware.md), or use --mode table")
    return hello


def run_session(
    link: Link,
    plan: Plan,
    duration_s: float,
    out_dir: str | Path,
    *,
    port_name: str = "",
    calibration: dict | None = None,
    heartbeat_s: float = 0.2,
    progress: Callable[[str], None] | None = None,
    stall: tuple[float, float] | None = None,
    on_tick: Callable[[float], None] | None = None,
    record: bool = True,
    metadata_extra: dict | None = None,
    retune: list[RetuneStep] | None = None,
    set_ids: list[int] | None = None,
    monitor=None,
) -> RunOutcome:
    """Run `plan` for `duration_s` (round(duration_s / TICK_S) ticks) and record it in `out_dir`; returns how it went.

    The run's length is a number of ticks, not of wall-clock seconds: the host sends STOP as soon as it has
    received the SAMPLE of the run's last tick (its tick number, START's tick + n_ticks, or a later one if
    that sample was lost), and the recording keeps the AFTER_STOP_TICKS samples after STOP's tick. The wall
    clock only caps the run (duration + max(CAP_MIN_S, CAP_FRACTION x duration)) should the samples stop
    coming; a run ended by the cap is incomplete (``ended`` says so).

    ``stall=(at_s, for_s)`` makes the host stop sending heartbeats for a while (fault
    injection: the robot's watchdog must stop it). ``on_tick(t)`` is called each heartbeat
    (tests use it to inject faults at a given time). ``retune``: SET_DRIVE / LOAD_PARAMS commands at given
    times, sent on the sample of the tick round(at_s / TICK_S) (`parse_retune`; LOAD_PARAMS of set k sends ``set_ids[k]``); they need a protocol v3 robot.
    ``monitor`` (`cpg.hardware.faults.FaultMonitor`): checks every running sample; a fault it finds is
    journalled (kind fault) and ends the run with STOP, the robot's safe state (legs straightened).
    """
    if not duration_s > 0:
        raise UserError(f"--duration must be > 0 s, got {duration_s!r}")
    out = Path(out_dir)
    for name in ("run.mcap", "run.rrd", "plan.mcap", "plan.rrd", RUN_JSON, PLAN_CSV):
        (out / name).unlink(missing_ok=True)  # an earlier run's, in this directory: they would outlive its journal
    journal = Journal(out)
    tracker = SampleTracker()
    ended, error, robot_stopped = "duration", None, False
    start_tick = None
    try:
        hello = upload(link, plan, calibration)
        n_ticks = int(round(duration_s / TICK_S))
        _write_plan(plan, out, n_ticks + 50)
        info = {
            "mode": plan.mode, "plan": plan.source, "plan_sha256": plan_sha256(plan.source), "port": port_name,
            "duration_s": duration_s,
            "firmware": hello.name, "protocol_version": hello.version, "tick_s": TICK_S,
            "neurons": plan.neuron_names, "calibration": calibration, **(metadata_extra or {}),
        }
        (out / RUN_JSON).write_text(json.dumps(info, indent=1))
        pending = list(retune or [])
        if pending and hello.version < 3:
            raise UserError(f"--retune needs a robot speaking protocol version 3; this one speaks {hello.version}")
        link.command(p.STREAM, p.stream_body(True, 1))
        link.drain_samples()
        link.drain_events()
        while pending and pending[0].at_s == 0:  # the run starts with these
            send_retune(link, journal, pending.pop(0), set_ids or [], time.monotonic())
        ack = link.command(p.START, p.start_body(p.MODES[plan.mode]))
        start_tick = ack.tick
        tracker.started(ack)
        t0 = time.monotonic()
        info["start_time"] = datetime.now(timezone.utc).isoformat(timespec="milliseconds")  # the robot run's true time
        journal.event(t0, ack.tick, "start", 0, plan.mode)
        (out / RUN_JSON).write_text(json.dumps(info, indent=1))
        next_beat = t0
        cap_s = duration_s + max(CAP_MIN_S, CAP_FRACTION * duration_s)
        while True:
            now = time.monotonic()
            if now - t0 >= cap_s:
                ended = (f"wall-clock cap: {ran_ticks(tracker, start_tick)} of {n_ticks} ticks' samples after {cap_s:g} s "
                         "(the samples stopped coming)")
                break
            first: list = []
            if stall and stall[0] <= now - t0 < stall[0] + stall[1]:
                time.sleep(min(0.05, stall[0] + stall[1] - (now - t0)))
            elif now >= next_beat:
                beat = link.command(p.HEARTBEAT)
                next_beat += heartbeat_s
                if beat.state == p.STATE_IDLE:
                    ended = f"robot stopped itself ({p.REASON_NAMES.get(beat.reason, beat.reason)})"
            else:
                first = _wait_sample(link, min(0.02, next_beat - now))  # woken by a sample: STOP follows the last at once
            stop_now = _collect(link, journal, tracker, start_tick, monitor, first=first)
            while pending and not stop_now and ran_ticks(tracker, start_tick) >= round(pending[0].at_s / TICK_S):
                send_retune(link, journal, pending.pop(0), set_ids or [], time.monotonic())  # on its tick's sample, as STOP
            journal.flush()
            if on_tick:
                on_tick(time.monotonic() - t0)
            if progress:
                progress(f"\r{time.monotonic() - t0:6.1f}/{duration_s:g} s  samples {tracker.received}  "
                         f"lost {tracker.lost}  frames bad {link.stats.bad_frames}  retries {link.stats.retries}")
            if stop_now or ended != "duration":
                ended = stop_now or ended
                break
            if ran_ticks(tracker, start_tick) >= n_ticks:  # the sample of the run's last tick (or a later one) is in
                break
    except KeyboardInterrupt:
        ended = "interrupted (Ctrl-C)"
    except LinkError as exc:
        ended, error = "link lost" if link.disconnected else "link error", str(exc)
    except UserError as exc:
        ended, error = "host error", str(exc)
    finally:
        stop_ack = _stop_robot(link)
        robot_stopped = stop_ack is not None
    if progress:
        progress("\n")
    try:
        until = None
        if robot_stopped and start_tick is not None:  # so that the recording ends with the robot's own word that it stopped
            until = (stop_ack.tick + AFTER_STOP_TICKS) % TICK_MODULUS
            give_up = time.monotonic() + (AFTER_STOP_TICKS + 25) * TICK_S
            while time.monotonic() < give_up and not _reached(tracker, until):
                _collect(link, journal, tracker, start_tick, first=_wait_sample(link, TICK_S), until=until)
        _collect(link, journal, tracker, start_tick, until=until)
        now = time.monotonic()
        journal.event(now, tracker.last.tick if tracker.last else 0,
                      "stop" if robot_stopped else "stop_unconfirmed", 0, ended)
        journal.event(now, 0, "end", tracker.received, error or "")
        journal.flush()
    except UserError as exc:
        error = error or str(exc)
    finally:
        journal.close()
    outcome = RunOutcome(out, tracker.received, tracker.lost, tracker.gaps, ended, robot_stopped, error)
    if start_tick is None:  # refused before START: whatever the robot streamed was no part of this run
        outcome.error = outcome.error or f"the run never started ({ended})"
    elif record and not journal.failed:
        try:
            outcome.files = finalise(out, metadata_extra=metadata_extra)
        except UserError as exc:
            outcome.error = outcome.error or str(exc)
    return outcome


def ran_ticks(tracker: SampleTracker, start_tick: int | None) -> int:
    """Ticks of the run the samples received so far reach: the last sample's tick minus START's (0 before any)."""
    if start_tick is None or tracker.last is None:
        return 0
    return (tracker.last.tick - start_tick) % TICK_MODULUS


def _reached(tracker: SampleTracker, tick: int) -> bool:
    """A sample of `tick` or a later one has been kept (modulo the counter)."""
    return tracker.last is not None and (tracker.last.tick - tick) % TICK_MODULUS < TICK_MODULUS // 2


def _wait_sample(link: Link, timeout_s: float) -> list:
    """Up to `timeout_s` for the next sample; returns it (as [(time, sample)]) or [] if none came."""
    try:
        return [link.samples.get(timeout=max(0.0, timeout_s))]
    except queue.Empty:
        return []


def _collect(link: Link, journal: Journal, tracker: SampleTracker, start_tick: int | None, monitor=None, *,
             first: list | None = None, until: int | None = None) -> str | None:
    """Journal the samples (`first`, then those queued) and events that arrived; returns why the run must end, if it
    must. ``until``: a tick after which samples are no part of the run's recording (dropped, the robot stopped)."""
    from .faults import FAULT_CODES

    reason = None
    for now, ev in link.drain_events():
        if isinstance(ev, p.Boot):
            if not tracker.reset_seen:
                journal.event(now, 0, "reset", 0, f"firmware rebooted (protocol {ev.version})")
            if monitor is not None and not tracker.reset_seen:
                journal.event(now, tracker.last.tick if tracker.last else 0, "fault", FAULT_CODES["brownout"],
                              "brownout: the firmware rebooted (BOOT)")
            tracker.reset_seen = True
            reason = "firmware reset mid-run (the robot rebooted and is stopped)"
        elif isinstance(ev, p.ParamsApplied):
            journal.event(now, ev.tick, "params_applied", ev.slot, f"parameter set {ev.slot} from run tick {ev.run_tick}")
        elif isinstance(ev, p.Error) and ev.code == p.ERR_WATCHDOG:
            journal.event(now, tracker.last.tick if tracker.last else 0, "watchdog", ev.detail, ev.describe())
            reason = "robot stopped itself (watchdog: no heartbeat for 0.5 s)"
        elif isinstance(ev, p.Error):
            journal.event(now, 0, "robot_error", ev.code, ev.describe())
    for now, s in (first or []) + link.drain_samples():
        if start_tick is None:
            continue  # the run never started: samples streamed from an earlier run belong to none
        if until is not None and 0 < (s.tick - until) % TICK_MODULUS < TICK_MODULUS // 2:
            continue  # after the recording's end (AFTER_STOP_TICKS after STOP)
        if tracker.last is None and (tracker.step(s) == 0 or tracker.goes_back(s)):
            continue  # sent before START was executed
        if tracker.goes_back(s):
            if not tracker.reset_seen:  # the BOOT frame itself may have been lost in the reset
                journal.event(now, s.tick, "reset", 0, "tick counter restarted")
                if monitor is not None:
                    journal.event(now, s.tick, "fault", FAULT_CODES["brownout"], "brownout: the tick counter restarted")
            tracker.reset_seen = True
            reason = reason or "firmware reset mid-run (tick counter restarted)"
            continue  # samples of the new boot belong to no run
        if tracker.is_duplicate(s):
            tracker.add(s)
            journal.event(now, s.tick, "duplicate", 1, "sample of this tick received again (not kept)")
            continue
        for gap in tracker.add(s):
            journal.event(now, gap.tick, "gap", gap.lost, gap.cause)
        journal.sample(now, s)
        if monitor is not None and s.state != p.STATE_IDLE and reason is None:
            found = monitor.check(s)
            if found:
                journal.event(now, s.tick, "fault", FAULT_CODES[found[0]], f"{found[0]}: {found[1]}")
                reason = f"fault detected ({found[0]}: {found[1]}); robot stopped, legs straightened"
    return reason


def _stop_robot(link: Link) -> p.Ack | None:
    """STOP until acknowledged (a few tries): its ACK (the tick it took effect after); None if the robot cannot be reached."""
    for _ in range(3):
        try:
            return link.command(p.STOP)
        except KeyboardInterrupt:
            continue
        except LinkError:
            if link.disconnected:
                return None
    return None


# --------------------------------------------------------------------------- recordings


def finalise(out_dir: str | Path, *, metadata_extra: dict | None = None) -> list[str]:
    """Write run.mcap/.rrd (source hardware) and plan.mcap/.rrd (source sim) from the journal; returns the files."""
    from cpg.record import Recorder, run_metadata

    out = Path(out_dir)
    data = read_journal(out)
    info = json.loads((out / RUN_JSON).read_text()) if (out / RUN_JSON).exists() else {}
    s = data.samples
    start = [e for e in data.events if e["kind"] == "start"]
    if not start:
        raise UserError(f"{out}: the run never started (no start event in the journal); nothing to record")
    if len(data) == 0:
        raise UserError(f"{out}: the journal holds no samples; nothing to record")
    start_tick = int(start[0]["tick"])
    started = _start_time(out, info)
    complete, ended = run_status(data.events)
    t = (s["tick"] - start_tick - 1) * TICK_S
    measured = {j: p.adc_to_deg(s[f"adc_{j}"].astype(float), k) for k, j in enumerate(p.JOINTS)}
    commanded = {j: s[f"command_cdeg_{j}"] / 100.0 for j in p.JOINTS}
    meta = run_metadata("hardware", source="hardware", extra={
        "mode": str(info.get("mode", "unknown")), "plan": str(info.get("plan", "")), "port": str(info.get("port", "")),
        "firmware": str(info.get("firmware", "")), "samples": str(len(data)),
        "plan_sha256": str(info.get("plan_sha256", "none")), "planned_duration_s": repr(info.get("duration_s")),
        "complete": "true" if complete else "false", "ended": ended,
        "duplicates": str(sum(int(e["count"]) for e in data.events if e["kind"] == "duplicate")),
        **(metadata_extra or {})}, start=started)
    # plan.rrd and run.rrd share one rerun recording: opened together, the plan overlays the run
    recording_id = str(uuid.uuid5(uuid.NAMESPACE_URL, f"cpg hardware run {meta['start_time']} {meta['plan_sha256']}"))
    files = []
    with Recorder(out / "run.mcap", out / "run.rrd", source="hardware", metadata=meta, recording_id=recording_id) as rec:
        rec.log_joint_angles(t, measured)  # /hardware/joints (deg) and /joints/measured (foxglove.JointStates, rad)
        rec.log_joint_states(t, "commanded", commanded)  # /joints/commanded, the same topic as the plan's
        rec.log_scalars(t, "commanded", commanded, units="deg")
        rec.log_scalars(t, "adc", {j: s[f"adc_{j}"] for j in p.JOINTS}, units="counts (10 bit)")
        rec.log_scalars(t, "pulse", {j: s[f"pulse_us_{j}"] for j in p.JOINTS}, units="us")
        if np.any(s["switches"] >= 0):  # protocol v2: the switches as the firmware read them (-1: not reported)
            rec.log_scalars(t, "switches", {name: np.where(s["switches"] >= 0, (s["switches"] >> k) & 1, -1)
                                            for k, name in enumerate(p.SWITCHES)}, units="1 closed, 0 open, -1 not reported")
        # the standard topics of every body (/sensors/adc, /sensors/angles, /sensors/switches when every sample has them)
        reported = len(s) > 0 and bool(np.all(s["switches"] >= 0))
        rec.log_sensors(t, adc_counts={j: s[f"adc_{j}"] for j in p.JOINTS}, angles_deg=measured,
                        switches={name: (s["switches"] >> k) & 1 for k, name in enumerate(p.SWITCHES)} if reported else None)
        rec.log_scalars(t, "link", {"state": s["state"], "overruns": s["overruns"], "late_us": s["late_us"],
                                    "run_tick": s["run_tick"]}, units="state code, count, us, tick")
        gaps = data.gaps()
        if gaps:
            gt = np.maximum(0.0, (np.array([int(g["tick"]) for g in gaps]) - start_tick - 1) * TICK_S)
            rec.log_scalars(gt, "gaps", {"lost_samples": [int(g["count"]) for g in gaps],
                                         "overrun": [1 if g["detail"] == CAUSE_OVERRUN else 0 for g in gaps]},
                            units="samples missing before t; overrun 1 = the firmware skipped them")
        _log_retuning(rec, data.events, start_tick)
        faults = [e for e in data.events if e["kind"] == "fault"]
        if faults:
            from .faults import ROBOT_FAULTS

            rec.log_scalars(np.maximum(0.0, (np.array([int(e["tick"]) for e in faults]) - start_tick - 1) * TICK_S), "faults",
                            {"fault": [int(e["count"]) for e in faults]},
                            units="fault detected at t: " + ", ".join(f"{k + 1} {n}" for k, n in enumerate(ROBOT_FAULTS)))
        names = info.get("neurons")
        bits = s["spikes"]
        if names and np.any(bits):
            ti, ni = [], []
            for k in range(len(names)):
                fired = np.flatnonzero((bits >> np.uint64(k)) & np.uint64(1))
                ti.extend(t[fired])
                ni.extend([k] * len(fired))
            order = np.argsort(ti, kind="stable")
            rec.log_spikes(np.asarray(ti)[order], np.asarray(ni)[order], names)
        _log_stick_figure(rec, t, measured)
    files += [str(out / "run.mcap"), str(out / "run.rrd")]
    if (out / PLAN_CSV).exists():
        plan = pd.read_csv(out / PLAN_CSV)
        ticks = plan["tick" if "tick" in plan.columns else "run_tick"].to_numpy()  # run_tick: a plan.csv of before
        keep = ticks <= (s["run_tick"].max() if len(data) else 0)
        tp = ticks[keep] * TICK_S
        planned = {j: plan[f"{j}_deg"].to_numpy()[keep] for j in p.JOINTS}
        ok = np.all([np.isfinite(v) for v in planned.values()], axis=0)
        with Recorder(out / "plan.mcap", out / "plan.rrd", source="sim", recording_id=recording_id,
                      metadata=run_metadata("hardware_plan", source="sim", start=started, extra={
                          "plan": str(info.get("plan", "")), "plan_sha256": str(info.get("plan_sha256", "none"))})) as rec:
            rec.log_joint_angles(tp[ok], {j: v[ok] for j, v in planned.items()})
            _log_stick_figure(rec, tp[ok], {j: v[ok] for j, v in planned.items()})
        files += [str(out / "plan.mcap"), str(out / "plan.rrd")]
    return files


def _log_retuning(rec, events: list[dict], start_tick: int) -> None:
    """/hardware/drive (each SET_DRIVE), /hardware/retune (each LOAD_PARAMS), at the tick they were acked, and /hardware/params_applied
    (each switch of parameter set, at the first tick the new set commanded)."""
    asked = [e for e in events if e["kind"] == "retune"]
    for what, topic, value, units in (("drive", "drive", lambda c: c / 65536, "the drive input's level from t on"),
                                      ("parameter set", "retune", float, "the parameter set requested at t (LOAD_PARAMS)")):
        mine = [e for e in asked if e["detail"].startswith(what)]
        if mine:
            rec.log_scalars(np.maximum(0.0, (np.array([int(e["tick"]) for e in mine]) - start_tick) * TICK_S), topic,
                            {"drive" if what == "drive" else "param_set": [value(int(e["count"])) for e in mine]}, units=units)
    applied = [e for e in events if e["kind"] == "params_applied"]
    if applied:
        rec.log_scalars((np.array([int(e["tick"]) for e in applied]) - start_tick) * TICK_S, "params_applied",
                        {"param_set": [int(e["count"]) for e in applied]}, units="the parameter set commanding from t on")


def _start_time(out: Path, info: dict) -> datetime:
    """When the robot started: run.json's start_time, written at START (a journal from before it had
    one: run.json's own modification time, written just before START)."""
    iso = info.get("start_time")
    if iso is not None:
        try:
            when = datetime.fromisoformat(str(iso))
        except ValueError:
            raise UserError(f"{out / RUN_JSON}: start_time {iso!r} is not an ISO 8601 time") from None
        if when.tzinfo is None:
            raise UserError(f"{out / RUN_JSON}: start_time {iso!r} has no time zone")
        return when
    stamp = (out / RUN_JSON).stat().st_mtime if (out / RUN_JSON).exists() else time.time()
    return datetime.fromtimestamp(stamp, timezone.utc)


def _log_stick_figure(rec, t, angles) -> None:
    try:
        from cpg.robot import pose
    except ImportError:
        return
    legs = pose(*(angles[j] for j in p.JOINTS))
    rec.log_stick_figure(t, {"left": legs.left.stick(), "right": legs.right.stick()})
