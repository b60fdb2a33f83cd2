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
