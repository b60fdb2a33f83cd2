"""A client for the robot's serial link: framing, retries, sequence tracking, a reader thread.

Commands wait for their ACK (or ERROR) and are resent with the same sequence number when
none comes (the firmware re-acknowledges a repeated command without repeating it). SAMPLE
frames go to a queue; frame losses are counted from the robot's sequence numbers.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field

from cpg.errors import UserError

from . import protocol as p

BAUD = 115200
#: bytes per read; with the port's 5 ms timeout the reader wakes ~200 times a second, not per byte
READ_CHUNK = 4096


class LinkError(UserError):
    """The robot answered with an ERROR, did not answer, or the port went away."""


def open_port(url: str, baud: int = BAUD, timeout_s: float = 0.005):
    """A pyserial port for a device path, pty or pyserial URL (loop://, socket://, spy://)."""
    import serial

    try:
        port = serial.serial_for_url(url, baudrate=baud, timeout=timeout_s, write_timeout=1.0)
        port.reset_input_buffer()  # whatever the robot sent before we listened
        return port
    except (serial.SerialException, ValueError, OSError) as exc:
        raise LinkError(f"--port {url}: cannot open ({exc})") from None


@dataclass
class LinkStats:
    frames: int = 0
    bad_frames: int = 0
    lost_frames: int = 0  # from gaps in the robot's frame sequence numbers
    retries: int = 0
    errors: list = field(default_factory=list)


class Link:
    """Talks to one robot over an open pyserial port; use as a context manager."""

    def __init__(self, port, *, ack_timeout_s: float = 0.1, retries: int = 10) -> None:
        self.port = port
        self.ack_timeout_s = ack_timeout_s
        self.retries = retries
        self.stats = LinkStats()
        self.samples: "queue.Queue[tuple[float, p.Sample]]" = queue.Queue()
        self.events: "queue.Queue[tuple[float, object]]" = queue.Queue()  # BOOT and unsolicited ERRORs
        self._replies: "queue.Queue[object]" = queue.Queue()
        self._decoder = p.FrameDecoder()
        self._seq = 0
        self._rx_seq: int | None = None
        self._lock = threading.Lock()
        self.disconnected: str | None = None
        self.hello: p.HelloReply | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read_loop, name="cpg-link-reader", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ reading

    def _read_loop(self) -> None:
        while not self._stop.is_set():
            try:
                data = self.port.read(READ_CHUNK)  # returns after the port's timeout with what arrived
            except Exception as exc:  # a pulled cable: SerialException, OSError, ...
                self.disconnected = f"{type(exc).__name__}: {exc}"
                self._replies.put(None)
                return
            if data:
                self._feed(data, time.monotonic())

    def _feed(self, data: bytes, now: float) -> None:
        before = self._decoder.bad_frames
        for msg_type, seq, body in self._decoder.feed(data):
            if self._rx_seq is not None:
                self.stats.lost_frames += (seq - self._rx_seq - 1) & 0xFF
            self._rx_seq = seq
            self.stats.frames += 1
            try:
                msg = p.parse(msg_type, body)
            except p.FrameError:
                self.stats.bad_frames += 1
                continue
            if isinstance(msg, p.Sample):
                self.samples.put((now, msg))
            elif isinstance(msg, p.Boot):
                self._rx_seq = 0
                self.events.put((now, msg))
            elif isinstance(msg, p.ParamsApplied):
                self.events.put((now, msg))
            elif isinstance(msg, p.Error) and msg.offending_type == 0:
                self.events.put((now, msg))  # watchdog, or a frame the robot could not read
            else:
                self._replies.put(msg)
        self.stats.bad_frames += self._decoder.bad_frames - before

    # ------------------------------------------------------------------ commands

    def send_raw(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except Exception as exc:
            self.disconnected = self.disconnected or f"{type(exc).__name__}: {exc}"
            raise LinkError(f"serial port lost while writing ({self.disconnected})") from None

    def command(self, msg_type: int, body: bytes = b"", *, retries: int | None = None):
        """Send one command and return its ACK (HELLO: its HelloReply); LinkError on ERROR or silence."""
        with self._lock:
            seq = self._seq
            self._seq = (self._seq + 1) & 0xFF
            frame = p.encode_frame(msg_type, seq, body)
            name = p.MESSAGE_NAMES.get(msg_type, f"message 0x{msg_type:02x}")
            for attempt in range((self.retries if retries is None else retries) + 1):
                if self.disconnected:
                    raise LinkError(f"serial port lost ({self.disconnected})")
                if attempt:
                    self.stats.retries += 1
                self.send_raw(frame)
                deadline = time.monotonic() + self.ack_timeout_s
                while (left := deadline - time.monotonic()) > 0:
                    try:
                        reply = self._replies.get(timeout=left)
                    except queue.Empty:
                        break
                    if reply is None:
                        raise LinkError(f"serial port lost ({self.disconnected})")
                    if isinstance(reply, p.Ack) and (reply.acked_type, reply.acked_seq) == (msg_type, seq):
                        return reply
                    if isinstance(reply, p.HelloReply) and msg_type == p.HELLO:
                        return reply
                    if isinstance(reply, p.Error) and (reply.offending_type, reply.offending_seq) == (msg_type, seq):
                        self.stats.errors.append(reply)
                        if reply.code == p.ERR_CRC:
                            break  # our frame was damaged on the way: resend
                        raise LinkError(f"robot refused {name}: {reply.describe()} (detail {reply.detail})")
            raise LinkError(f"no answer to {name} after {attempt + 1} tries "
                            f"({self.ack_timeout_s:g} s each): is the robot connected and powered?")

    def handshake(self) -> p.HelloReply:
        """HELLO with this host's protocol version; a robot that speaks an older one this host still
        speaks (PROTOCOL_MIN_VERSION ..) is greeted again in its version; any other is refused."""
        version = p.PROTOCOL_VERSION
        for _ in range(2):
            try:
                reply = self.command(p.HELLO, p.hello_body(version))
                break
            except LinkError as exc:
                if "protocol version mismatch" not in str(exc):
                    raise
                err = self.stats.errors[-1]
                if version == p.PROTOCOL_VERSION and p.PROTOCOL_MIN_VERSION <= err.detail < p.PROTOCOL_VERSION:
                    version = err.detail
                    continue
                raise LinkError(
                    f"the robot's firmware speaks protocol version {err.detail}, this host speaks "
                    f"{p.PROTOCOL_MIN_VERSION} .. {p.PROTOCOL_VERSION}: flash firmware built from this checkout "
                    "(docs/hardware.md)") from None
        if reply.version != version:
            raise LinkError(f"the robot's firmware speaks protocol version {reply.version}, this host speaks "
                            f"{p.PROTOCOL_VERSION}: flash firmware built from this checkout (docs/hardware.md)")
        if reply.joints != len(p.JOINTS):
            raise LinkError(f"the robot reports {reply.joints} joints; this host drives {len(p.JOINTS)}")
        self.hello = reply
        return reply

    def drain_samples(self) -> list[tuple[float, p.Sample]]:
        out = []
        while True:
            try:
                out.append(self.samples.get_nowait())
            except queue.Empty:
                return out

    def drain_events(self) -> list[tuple[float, object]]:
        out = []
        while True:
            try:
                out.append(self.events.get_nowait())
            except queue.Empty:
                return out

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        try:
            self.port.close()
        except Exception:
            pass

    def __enter__(self) -> "Link":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
