"""The RedBot serial link, protocol version 3 (versions 1 and 2 still spoken; docs/protocol.md): frames, messages, angles.

A frame on the wire is ``COBS(type u8, seq u8, body, crc16 LE) 0x00``; the CRC is
CRC-16/CCITT-FALSE over type, seq and body. Every number here mirrors
firmware/link/protocol.h (a test compares the two). Pure functions, no I/O.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass

from cobs import cobs as _cobs

from cpg.robot.servos import (ADC_CENTRE, ADC_MAX, ADC_SPAN_DEG, NEUTRAL_DEG, PULSE_CENTRE_US, PULSE_MAX_US,  # noqa: F401
                              PULSE_MIN_US, PULSE_US_PER_DEG, adc_to_deg)

PROTOCOL_VERSION = 3  # v3: SET_DRIVE, LOAD_PARAMS, PARAMS_APPLIED (re-tuning while running)
PROTOCOL_MIN_VERSION = 1  # the oldest version this host still speaks (v1: SAMPLE without switches)
#: switch bits of a v2 SAMPLE (bit k = SWITCHES[k] closed): table03's foot and shin switches
SWITCHES = ("left_foot", "right_foot", "left_shin", "right_shin")
JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
MAX_BODY = 240
TICK_US = 20000
WATCHDOG_TICKS = 25

# message types
HELLO, HEARTBEAT, SET_PARAM, TABLE_BEGIN, TABLE_CHUNK, START, STOP, STREAM, SET_DRIVE, LOAD_PARAMS = range(0x01, 0x0B)
ACK, HELLO_REPLY, SAMPLE, ERROR, BOOT, PARAMS_APPLIED = range(0x80, 0x86)
MESSAGE_NAMES = {HELLO: "HELLO", HEARTBEAT: "HEARTBEAT", SET_PARAM: "SET_PARAM", TABLE_BEGIN: "TABLE_BEGIN",
                 TABLE_CHUNK: "TABLE_CHUNK", START: "START", STOP: "STOP", STREAM: "STREAM", ACK: "ACK",
                 HELLO_REPLY: "HELLO_REPLY", SAMPLE: "SAMPLE", ERROR: "ERROR", BOOT: "BOOT", SET_DRIVE: "SET_DRIVE",
                 LOAD_PARAMS: "LOAD_PARAMS", PARAMS_APPLIED: "PARAMS_APPLIED"}

STATE_IDLE, STATE_TABLE, STATE_CPG = 0, 1, 2
STATE_NAMES = {STATE_IDLE: "idle", STATE_TABLE: "table", STATE_CPG: "cpg"}
MODE_TABLE, MODE_CPG = 1, 2
MODES = {"table": MODE_TABLE, "cpg": MODE_CPG}
REASON_BOOT, REASON_HOST_STOP, REASON_WATCHDOG, REASON_RUNNING = 0, 1, 2, 3
REASON_NAMES = {REASON_BOOT: "boot", REASON_HOST_STOP: "host stop", REASON_WATCHDOG: "watchdog", REASON_RUNNING: "running"}

ERROR_NAMES = {
    1: "unknown message type", 2: "bad length", 3: "bad table offset", 4: "empty or incomplete table",
    5: "COBS error", 6: "CRC error", 7: "watchdog: no host frame for 0.5 s, legs straightened",
    8: "protocol version mismatch", 9: "bad parameter", 10: "mode not available", 11: "frame too long",
    12: "busy (robot is running)", 13: "no version handshake yet",
    14: "unknown parameter set (the firmware holds another set there)",
}
ERR_UNKNOWN_TYPE, ERR_BAD_LENGTH, ERR_BAD_PARAM, ERR_BAD_MODE, ERR_UNKNOWN_SET = 1, 2, 9, 10, 14
#: SET_DRIVE's range: |drive| <= DRIVE_MAX (Q16.16 on the wire)
DRIVE_MAX = 1000.0
ERR_COBS, ERR_CRC, ERR_WATCHDOG, ERR_VERSION = 5, 6, 7, 8

PARAM_WATCHDOG_TICKS = 0x01


def param_cal_gain(joint: int) -> int:
    return 0x10 + joint


def param_cal_offset(joint: int) -> int:
    return 0x20 + joint


def param_home(joint: int) -> int:
    return 0x30 + joint


# angles (docs/protocol.md, "Angles"); the pulse mapping and its limits are the servos' own
# (PULSE_CENTRE_US, PULSE_US_PER_DEG, PULSE_MIN_US, PULSE_MAX_US from cpg.robot.servos, their one home), and so
# are the potentiometers' ADC mapping (ADC_CENTRE, ADC_MAX, ADC_SPAN_DEG, NEUTRAL_DEG, adc_to_deg)
HOME_DEG = (0.0, 180.0, 0.0, 180.0)  # the stopped pose: straight legs
HELLO_FLAG_CPG = 0x01


def pulse_to_deg(pulse_us, joint: int):
    return NEUTRAL_DEG[joint] + (pulse_us - PULSE_CENTRE_US) / PULSE_US_PER_DEG


# --------------------------------------------------------------------------- framing


class FrameError(ValueError):
    """A frame that does not decode (COBS) or check (length, CRC)."""


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF)."""
    return binascii.crc_hqx(data, 0xFFFF)


def cobs_encode(data: bytes) -> bytes:
    """COBS (Cheshire & Baker 1999) by the `cobs` package; no 0x00 in the result, the delimiter not added.

    Byte-identical to the firmware's link/cobs.c for every frame of this protocol (at most
    2 + MAX_BODY + 2 = 244 bytes, under COBS's 254-byte block; tests/test_hardware_protocol.py
    checks every length against an independent encoder). Only a run of 254 non-zero bytes at
    the very end differs: the package writes the minimal form, cobs.c one more 0x01 code
    byte; each decoder reads both.
    """
    return _cobs.encode(bytes(data))


def cobs_decode(data: bytes) -> bytes:
    """The data of one COBS block sequence (no delimiter); FrameError if it is not valid COBS."""
    try:
        return _cobs.decode(bytes(data))
    except _cobs.DecodeError as exc:
        raise FrameError(f"COBS: {exc}") from None


def encode_frame(msg_type: int, seq: int, body: bytes = b"") -> bytes:
    if len(body) > MAX_BODY:
        raise ValueError(f"body of {len(body)} bytes exceeds {MAX_BODY}")
    raw = bytes([msg_type, seq & 0xFF]) + body
    return cobs_encode(raw + struct.pack("<H", crc16(raw))) + b"\x00"


def decode_frame(encoded: bytes) -> tuple[int, int, bytes]:
    """(type, seq, body) of one frame without its 0x00 delimiter; FrameError if it is damaged."""
    raw = cobs_decode(encoded)
    if len(raw) < 4:
        raise FrameError(f"frame of {len(raw)} bytes is shorter than type, seq and CRC")
    if crc16(raw[:-2]) != struct.unpack("<H", raw[-2:])[0]:
        raise FrameError("CRC mismatch")
    return raw[0], raw[1], raw[2:-2]


class FrameDecoder:
    """Feeds bytes, yields (type, seq, body); damaged frames are counted and skipped.

    A 0x00 ends every frame, so after any loss the decoder is back in step at the next
    delimiter: the bytes in between are one damaged frame (counted in ``bad_frames``).
    """

    def __init__(self, max_frame: int = 2 * MAX_BODY) -> None:
        self._buf = bytearray()
        self.max_frame = max_frame
        self.bad_frames = 0
        self.frames = 0

    def feed(self, data: bytes):
        out = []
        data = bytes(data)
        start = 0
        while True:
            end = data.find(b"\x00", start)
            if end < 0:
                self._buf += data[start:]
                if len(self._buf) > self.max_frame:
                    self._buf.clear()
                    self.bad_frames += 1
                break
            self._buf += data[start:end]
            start = end + 1
            if self._buf:
                try:
                    out.append(decode_frame(bytes(self._buf)))
                    self.frames += 1
                except FrameError:
                    self.bad_frames += 1
                self._buf.clear()
        return out


# --------------------------------------------------------------------------- messages


@dataclass(frozen=True)
class Ack:
    acked_type: int
    acked_seq: int
    state: int
    reason: int
    tick: int
    overruns: int
    table_fill: int


@dataclass(frozen=True)
class HelloReply:
    version: int
    joints: int
    table_capacity: int
    tick_us: int
    flags: int
    neurons: int
    name: str

    @property
    def has_cpg(self) -> bool:
        return bool(self.flags & HELLO_FLAG_CPG)


@dataclass(frozen=True)
class Sample:
    tick: int
    run_tick: int
    state: int
    reason: int
    overruns: int
    late_us: int
    adc: tuple[int, ...]
    pulse_us: tuple[int, ...]
    command_cdeg: tuple[int, ...]
    spikes: int
    switches: int | None = None  # v2: bit k = SWITCHES[k] closed; None: a v1 SAMPLE carries no switches


@dataclass(frozen=True)
class Error:
    code: int
    offending_type: int
    offending_seq: int
    detail: int

    def describe(self) -> str:
        what = ERROR_NAMES.get(self.code, f"error code {self.code}")
        about = MESSAGE_NAMES.get(self.offending_type)
        return what + (f" (in reply to {about})" if about and self.code != ERR_WATCHDOG else "")


@dataclass(frozen=True)
class Boot:
    version: int


@dataclass(frozen=True)
class ParamsApplied:
    """v3: the firmware switched to parameter set `slot` at a period boundary; it commands from `run_tick` on."""

    slot: int
    run_tick: int
    tick: int


_SAMPLE = struct.Struct("<IIBBHH" + "HHh" * 4 + "QB")  # v1; v2 appends u8 switches


def parse(msg_type: int, body: bytes):
    """The message object of a robot -> host frame; FrameError for a wrong length or unknown type."""
    try:
        if msg_type == ACK:
            return Ack(*struct.unpack("<BBBBIHH", body))
        if msg_type == SAMPLE:
            switches = None
            if len(body) == _SAMPLE.size + 1:
                body, switches = body[:-1], body[-1]
            v = _SAMPLE.unpack(body)
            joints = v[-1]
            if joints != len(JOINTS):
                raise FrameError(f"SAMPLE for {joints} joints; this host knows {len(JOINTS)}")
            per = v[6:18]
            return Sample(v[0], v[1], v[2], v[3], v[4], v[5], tuple(per[0::3]), tuple(per[1::3]), tuple(per[2::3]), v[18],
                          switches)
        if msg_type == HELLO_REPLY:
            fixed = struct.unpack("<HBHIBB", body[:11])
            return HelloReply(*fixed, body[11:].decode("ascii", "replace"))
        if msg_type == ERROR:
            return Error(*struct.unpack("<BBBH", body))
        if msg_type == BOOT:
            return Boot(*struct.unpack("<H", body))
        if msg_type == PARAMS_APPLIED:
            return ParamsApplied(*struct.unpack("<BII", body))
    except struct.error as exc:
        raise FrameError(f"{MESSAGE_NAMES.get(msg_type, msg_type)}: {exc}") from None
    raise FrameError(f"unknown message type 0x{msg_type:02x}")


def hello_body(version: int = PROTOCOL_VERSION) -> bytes:
    return struct.pack("<H", version)


def set_param_body(param: int, value: int) -> bytes:
    return struct.pack("<Bi", param, int(value))


def table_begin_body(rows: int) -> bytes:
    return struct.pack("<H", rows)


def table_chunk_body(offset: int, rows_cdeg) -> bytes:
    rows = [tuple(int(v) for v in row) for row in rows_cdeg]
    body = struct.pack("<HB", offset, len(rows))
    for row in rows:
        body += struct.pack(f"<{len(JOINTS)}h", *row)
    return body


#: rows per TABLE_CHUNK that fit in MAX_BODY
CHUNK_ROWS = (MAX_BODY - 3) // (2 * len(JOINTS))


def start_body(mode: int) -> bytes:
    return bytes([mode])


def stream_body(on: bool, decimation: int = 1) -> bytes:
    return bytes([1 if on else 0, decimation])


def set_drive_body(drive: float) -> bytes:
    """SET_DRIVE (v3): the drive input's level, Q16.16 (the firmware refuses |drive| > DRIVE_MAX: ERROR 9)."""
    return struct.pack("<i", drive_q16(drive))


def drive_q16(drive: float) -> int:
    """The drive level on the wire (Q16.16, rounded); the chip's level is this / 65536 exactly."""
    return int(round(float(drive) * 65536))


def load_params_body(slot: int, set_id: int) -> bytes:
    """LOAD_PARAMS (v3): switch to parameter set `slot` (whose identity must be `set_id`) at the next period boundary."""
    return struct.pack("<BI", slot, set_id & 0xFFFFFFFF)
