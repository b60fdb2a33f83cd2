"""Fault injection between the host and the robot: a pyserial port wrapper (tests, benchmark).

`FaultyPort` damages the byte stream in both directions with a seeded generator: drops
bytes, flips bits, inserts garbage between frames, and can "pull the cable" at a given
time. It also decodes the clean robot -> host stream itself, so it knows every SAMPLE the
robot really sent: the oracle against which the host's gap detection is checked.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import protocol as p


@dataclass
class FaultCounts:
    dropped_bytes: int = 0
    flipped_bits: int = 0
    garbage_bursts: int = 0
    damaged_frames_to_host: int = 0
    damaged_frames_to_robot: int = 0
    sent_sample_ticks: list = field(default_factory=list)  # every SAMPLE the robot sent (clean stream)


class FaultyPort:
    """Wraps a pyserial port; probabilities are per byte (drop, flip) and per frame (garbage)."""

    def __init__(self, inner, *, seed: int = 0, drop: float = 0.0, flip: float = 0.0, garbage: float = 0.0,
                 to_robot: bool = True, to_host: bool = True, disconnect_after_s: float | None = None) -> None:
        self.inner = inner
        self.rng = np.random.default_rng(seed)
        self.drop, self.flip, self.garbage = drop, flip, garbage
        self.to_robot, self.to_host = to_robot, to_host
        self.disconnect_at = None if disconnect_after_s is None else time.monotonic() + disconnect_after_s
        self.counts = FaultCounts()
        self._oracle = p.FrameDecoder()
        self._frame_hit = {True: False, False: False}

    def _check_cable(self) -> None:
        if self.disconnect_at is not None and time.monotonic() >= self.disconnect_at:
            import serial

            raise serial.SerialException("device disconnected (fault injection)")

    def _damage(self, data: bytes, to_host: bool) -> bytes:
        out = bytearray()
        for byte in data:
            if self.rng.random() < self.drop:
                self.counts.dropped_bytes += 1
                self._frame_hit[to_host] = True
                continue
            if self.rng.random() < self.flip:
                byte ^= 1 << int(self.rng.integers(8))
                self.counts.flipped_bits += 1
                self._frame_hit[to_host] = True
            out.append(byte)
        return bytes(out)

    def _process(self, data: bytes, to_host: bool) -> bytes:
        enabled = self.to_host if to_host else self.to_robot
        if not enabled:
            return data
        out = bytearray()
        # walk frame by frame (delimiters of the clean stream), so damage is counted per frame
        start = 0
        while start < len(data):
            end = data.find(b"\x00", start)
            piece = data[start:] if end < 0 else data[start:end + 1]
            start = len(data) if end < 0 else end + 1
            out += self._damage(piece, to_host)
            if end >= 0:  # a frame ended here
                if self._frame_hit[to_host]:
                    if to_host:
                        self.counts.damaged_frames_to_host += 1
                    else:
                        self.counts.damaged_frames_to_robot += 1
                self._frame_hit[to_host] = False
                if self.rng.random() < self.garbage:
                    n = int(self.rng.integers(1, 12))
                    out += bytes(self.rng.integers(0, 256, n, dtype=np.uint8))
                    self.counts.garbage_bursts += 1
        return bytes(out)

    # pyserial surface used by cpg.hardware.link
    @property
    def in_waiting(self) -> int:
        self._check_cable()
        return self.inner.in_waiting

    def read(self, size: int = 1) -> bytes:
        self._check_cable()
        data = self.inner.read(size)
        for msg_type, _seq, body in self._oracle.feed(data):
            if msg_type == p.SAMPLE:
                self.counts.sent_sample_ticks.append(p.parse(msg_type, body).tick)
        return self._process(data, to_host=True)

    def write(self, data: bytes) -> int:
        self._check_cable()
        self.inner.write(self._process(bytes(data), to_host=False))
        return len(data)

    def close(self) -> None:
        self.inner.close()


# --------------------------------------------------------------------------- faults a robot has (issue 23 item 5)
#
# Injected into the physics plant (the robot's body) or the chip, detected by the host from the SAMPLE stream
# (`FaultMonitor`) or, for a brown-out, by the chip's own reset (BOOT, tick counter restarted); the run then
# ends with STOP: the firmware straightens the legs in that tick (docs/hardware.md, "Faults").

ROBOT_FAULTS = ("stuck_switch", "noisy_pot", "disconnected_pot", "stalled_servo", "brownout")
#: the code of each fault on /hardware/faults (MCAP)
FAULT_CODES = {name: k + 1 for k, name in enumerate(ROBOT_FAULTS)}


@dataclass(frozen=True)
class RobotFault:
    """One fault from `at_s` seconds after START on: `kind` in ROBOT_FAULTS; `joint` (noisy/disconnected
    pot, stalled servo) or `switch` (stuck switch: a name of protocol.SWITCHES) and `level` (the stuck
    switch's state 1 closed / 0 open; the disconnected pot's rail count 0 or 1023; the noise's sigma in counts)."""

    kind: str
    at_s: float = 2.0
    joint: str = "left_hip"
    switch: str = "left_foot"
    level: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        from cpg.errors import UserError

        if self.kind not in ROBOT_FAULTS:
            raise UserError(f"fault {self.kind!r}: faults are {', '.join(ROBOT_FAULTS)}")
        if self.joint not in p.JOINTS or self.switch not in p.SWITCHES:
            raise UserError(f"fault {self.kind}: joint {self.joint!r} / switch {self.switch!r} unknown")
        if not (np.isfinite(self.at_s) and self.at_s >= 0):
            raise UserError(f"fault {self.kind}: at_s must be a finite time >= 0, got {self.at_s!r}")


class FaultyPlant:
    """A `PhysicsPlant` with a `RobotFault` (not brownout: that is the chip's) armed from the session's clock:
    `arm(t)` (the session's on_tick, seconds since START) switches it on at `fault.at_s`. The plant's
    own sensor model and physics are untouched; the fault acts on what leaves them."""

    def __init__(self, plant, fault: RobotFault) -> None:
        self.plant, self.fault = plant, fault
        self.active = False
        self.rng = np.random.default_rng(fault.seed)
        self.j = p.JOINTS.index(fault.joint)

    def arm(self, t_s: float) -> None:
        if not self.active and t_s >= self.fault.at_s:
            self.active = True
            if self.fault.kind == "stalled_servo":
                self.plant.torque_scale[self.j] = 0.0  # the servo's motor gives nothing: the joint only swings passively

    def adc(self):
        counts = self.plant.adc()
        if self.active and self.fault.kind == "disconnected_pot":
            counts[self.j] = int(self.fault.level)  # the wiper open: the input floats to a rail
        elif self.active and self.fault.kind == "noisy_pot":
            noisy = counts[self.j] + self.rng.normal(0.0, self.fault.level)
            counts[self.j] = int(np.clip(np.round(noisy), 0, p.ADC_MAX))
        return counts

    def switches(self) -> int:
        bits = self.plant.switches()
        if self.active and self.fault.kind == "stuck_switch":
            b = 1 << p.SWITCHES.index(self.fault.switch)
            bits = (bits | b) if self.fault.level else (bits & ~b)
        return bits

    def __getattr__(self, name):  # set_pulse, advance_tick, joint_deg, foot_normal_n, ...
        return getattr(self.plant, name)


@dataclass(frozen=True)
class MonitorSettings:
    """The host's fault detectors (docs/hardware.md, "Faults"); the numbers are physical bounds, not fits:

    - rail_counts: a count this close to 0 or 1023 is off every joint's mechanical range (hips +-90 deg:
      171 .. 853; knees 60 .. 180 deg: 228 .. 683), `rail_ticks` in a row: a disconnected potentiometer;
    - slew_counts: a tick-to-tick change above what the fastest servo can move in a tick (table01, 6 V:
      60 deg in 0.09 s = 13.3 deg per 20 ms tick = 51 counts) with a 20 % margin; `jumps` of them within
      `jump_window` ticks: a noisy potentiometer;
    - stuck_s: a foot switch that keeps its state this long while the other foot's switch changed at
      least twice (the robot is stepping): stuck;
    - stall_deg / stall_s: a joint whose measured angle stays this far from its command (the command of
      the tick before: the servo's target while the reading was taken) for this long: a stalled servo.
    """

    rail_counts: int = 2
    rail_ticks: int = 3
    slew_counts: int = 61
    jumps: int = 3
    jump_window: int = 25
    stuck_s: float = 3.0
    stall_deg: float = 30.0
    stall_s: float = 0.5


class FaultMonitor:
    """Fed every running SAMPLE in order (`check`); returns (kind, detail) of the first fault it sees."""

    def __init__(self, settings: MonitorSettings = MonitorSettings(), tick_s: float = p.TICK_US * 1e-6) -> None:
        self.s, self.tick_s = settings, tick_s
        self.prev = None
        self.rail = np.zeros(len(p.JOINTS), dtype=int)
        self.jumps: list[list[int]] = [[] for _ in p.JOINTS]
        self.off = np.zeros(len(p.JOINTS), dtype=int)
        self.since_change = [0] * len(p.SWITCHES)
        self.changes: list[list[int]] = [[] for _ in p.SWITCHES]
        self.n = 0

    def check(self, s) -> tuple[str, str] | None:
        cfg, n = self.s, self.n
        self.n += 1
        adc = np.asarray(s.adc)
        at_rail = (adc <= cfg.rail_counts) | (adc >= p.ADC_MAX - cfg.rail_counts)
        self.rail = np.where(at_rail, self.rail + 1, 0)
        found = None
        for j in np.flatnonzero(self.rail >= cfg.rail_ticks):
            found = found or ("disconnected_pot", f"{p.JOINTS[j]} potentiometer at the rail ({adc[j]} counts) for {self.rail[j]} ticks")
        prev = self.prev
        self.prev = s
        if prev is None:
            return found
        for j in range(len(p.JOINTS)):
            if abs(int(adc[j]) - int(prev.adc[j])) > cfg.slew_counts and not at_rail[j]:
                self.jumps[j] = [t for t in self.jumps[j] if t > n - cfg.jump_window] + [n]
                if len(self.jumps[j]) >= cfg.jumps:
                    found = found or ("noisy_pot", f"{p.JOINTS[j]} potentiometer jumped more than the servo can move "
                                                    f"({cfg.slew_counts} counts a tick) {len(self.jumps[j])} times in {cfg.jump_window} ticks")
            measured = p.adc_to_deg(int(adc[j]), j)
            off = abs(measured - prev.command_cdeg[j] / 100.0) > cfg.stall_deg
            self.off[j] = self.off[j] + 1 if off and not at_rail[j] else 0
            if self.off[j] * self.tick_s >= cfg.stall_s:
                found = found or ("stalled_servo", f"{p.JOINTS[j]} {measured:.0f} deg, commanded {prev.command_cdeg[j] / 100:.0f} deg, "
                                                   f"more than {cfg.stall_deg:g} deg apart for {self.off[j] * self.tick_s:.2f} s")
        if s.switches is not None and prev.switches is not None:
            for b, name in enumerate(p.SWITCHES[:2]):  # the feet (the model's shins never close)
                if ((s.switches ^ prev.switches) >> b) & 1:
                    self.since_change[b] = 0
                    self.changes[b] = [t for t in self.changes[b] if t > n - cfg.stuck_s / self.tick_s] + [n]
                else:
                    self.since_change[b] += 1
            for b, name in enumerate(p.SWITCHES[:2]):
                other = [t for t in self.changes[1 - b] if t > n - cfg.stuck_s / self.tick_s]
                if self.since_change[b] * self.tick_s >= cfg.stuck_s and len(other) >= 2:
                    state = "closed" if (s.switches >> b) & 1 else "open"
                    found = found or ("stuck_switch", f"{name} switch {state} for {self.since_change[b] * self.tick_s:.1f} s "
                                                      f"while the other foot stepped {len(other)} times")
        return found


class MiscaledJoint:
    """A `PhysicsPlant` whose servo on `joint` has the wrong angle-to-pulse transfer function the thesis found on the
    RedBot (Figure 45: a knee commanded to 120 deg reached 140): the pulse the firmware sets commands angle a, the
    servo goes to 180 - (180 - a) (180 - reached) / (180 - commanded), as `cpg.physics.validation.miscaled` maps it
    in physics only. Applied to the pulse (10 us per degree, rounded to the microsecond the servo resolves); the
    firmware, the link and the plant's log (the pulses the firmware set) are untouched."""

    def __init__(self, plant, joint: str, commanded_deg: float, reached_deg: float) -> None:
        from cpg.errors import UserError

        if joint not in p.JOINTS:
            raise UserError(f"mis-scaled joint {joint!r}: joints are {', '.join(p.JOINTS)}")
        if not (commanded_deg < 180.0 and reached_deg <= 180.0):
            raise UserError(f"mis-scaled {joint}: the commanded angle must be below 180 deg and the reached one at most 180, "
                            f"got {commanded_deg:g} -> {reached_deg:g}")
        self.plant, self.j = plant, p.JOINTS.index(joint)
        self.scale = (180.0 - reached_deg) / (180.0 - commanded_deg)

    def set_pulse(self, joint: int, pulse_us: int) -> None:
        if joint == self.j:
            a = p.pulse_to_deg(pulse_us, joint)
            reached = 180.0 - (180.0 - a) * self.scale
            pulse_us = p.PULSE_CENTRE_US + round((reached - p.NEUTRAL_DEG[joint]) * p.PULSE_US_PER_DEG)
        self.plant.set_pulse(joint, pulse_us)

    def __getattr__(self, name):  # advance_tick, adc, switches, joint_deg, foot_normal_n, sim, d, ...
        return getattr(self.plant, name)
