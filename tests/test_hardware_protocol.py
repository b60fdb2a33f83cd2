"""The serial link's framing and message codec: COBS, CRC-16, frames, resynchronisation on loop://."""

import re
import struct
from pathlib import Path

import numpy as np
import pytest
import serial

from cpg.hardware import protocol as p

REPO = Path(__file__).resolve().parents[1]


# Published COBS examples (Cheshire & Baker 1999; the Wikipedia table, delimiter removed).
COBS_VECTORS = [
    (b"\x00", b"\x01\x01"),
    (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x00\x11\x00", b"\x01\x02\x11\x01"),
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
    (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
    (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255))),
    (bytes(range(0, 255)), b"\x01\xff" + bytes(range(1, 255))),
    (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff"),
    (bytes(range(2, 256)) + b"\x00", b"\xff" + bytes(range(2, 256)) + b"\x01\x01"),
    (bytes(range(3, 256)) + b"\x00\x01", b"\xfe" + bytes(range(3, 256)) + b"\x02\x01"),
]


@pytest.mark.parametrize("raw,encoded", COBS_VECTORS)
def test_cobs_matches_published_examples(raw, encoded):
    assert p.cobs_encode(raw) == encoded
    assert p.cobs_decode(encoded) == raw


def test_cobs_round_trips_random_data_and_never_emits_zero():
    rng = np.random.default_rng(7)
    for n in [0, 1, 2, 253, 254, 255, 256, 508, 509, 1000]:
        for density in (0.0, 0.01, 0.5):
            data = bytes(rng.integers(1, 256, n, dtype=np.uint8))
            data = bytes(b if rng.random() > density else 0 for b in data)
            enc = p.cobs_encode(data)
            assert 0 not in enc
            assert len(enc) <= n + n // 254 + 1
            assert p.cobs_decode(enc) == data


def test_cobs_refuses_invalid_input_as_frame_errors():
    for bad in (b"\x05\x11\x22", b"\x03\x00\x01", b"\x02", b"\x00"):
        with pytest.raises(p.FrameError, match="COBS"):
            p.cobs_decode(bad)


@pytest.fixture(scope="module")
def firmware_cobs(tmp_path_factory):
    """The firmware's own firmware/link/cobs.c, compiled for the host and loaded with ctypes."""
    import ctypes
    import shutil
    import subprocess

    if shutil.which("gcc") is None:
        pytest.skip("gcc missing (apt-get install -y gcc)")
    lib = tmp_path_factory.mktemp("cobs") / "libcobs.so"
    subprocess.run(["gcc", "-O2", "-std=c99", "-Wall", "-Werror", "-shared", "-fPIC", "-o", str(lib),
                    str(REPO / "firmware" / "link" / "cobs.c")], check=True)
    so = ctypes.CDLL(str(lib))
    so.cobs_encode.restype = ctypes.c_size_t
    so.cobs_encode.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p]
    so.cobs_decode.restype = ctypes.c_int
    so.cobs_decode.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p]

    def encode(data: bytes) -> bytes:
        out = ctypes.create_string_buffer(len(data) + len(data) // 254 + 2)
        n = so.cobs_encode(data, len(data), out)
        return out.raw[:n]

    def decode(data: bytes) -> bytes | None:
        out = ctypes.create_string_buffer(len(data) + 1)
        n = so.cobs_decode(data, len(data), out)
        return None if n < 0 else out.raw[:n]

    return encode, decode


def test_cobs_package_and_firmware_c_agree_on_every_frame_length(firmware_cobs):
    """Every frame this protocol can form (type, seq, up to MAX_BODY bytes, CRC: at most 244 bytes) is
    encoded byte for byte as the firmware's cobs.c encodes it, and each side decodes the other's."""
    c_encode, c_decode = firmware_cobs
    rng = np.random.default_rng(11)
    for n in range(0, 2 + p.MAX_BODY + 2 + 1):
        for density in (0.0, 0.05, 0.5, 1.0):
            data = bytes(b if rng.random() >= density else 0 for b in rng.integers(1, 256, n, dtype=np.uint8))
            enc = p.cobs_encode(data)
            assert enc == c_encode(data), (n, density)
            assert c_decode(enc) == data and p.cobs_decode(enc) == data
    body = bytes(rng.integers(0, 256, p.MAX_BODY, dtype=np.uint8))
    frame = p.encode_frame(p.SAMPLE, 7, body)
    raw = bytes([p.SAMPLE, 7]) + body
    assert frame == c_encode(raw + struct.pack("<H", p.crc16(raw))) + b"\x00"


def test_cobs_long_runs_decode_both_ways(firmware_cobs):
    """Beyond any frame (254 non-zero bytes at the end) the two encoders differ by one trailing 0x01 code
    (the package writes the minimal form); each decoder reads the other's form."""
    c_encode, c_decode = firmware_cobs
    data = bytes(range(1, 255))
    assert c_encode(data) == p.cobs_encode(data) + b"\x01"
    assert p.cobs_decode(c_encode(data)) == data and c_decode(p.cobs_encode(data)) == data
    rng = np.random.default_rng(5)
    for n in (253, 254, 255, 508, 509, 600):
        data = bytes(rng.integers(1, 256, n, dtype=np.uint8))
        assert p.cobs_decode(c_encode(data)) == data and c_decode(p.cobs_encode(data)) == data


def test_crc16_ccitt_false_check_value():
    assert p.crc16(b"123456789") == 0x29B1  # the catalogue's check value for CRC-16/CCITT-FALSE


def test_frame_round_trip_and_damage_detection():
    body = bytes(range(40))
    frame = p.encode_frame(p.SAMPLE, 200, body)
    assert frame.endswith(b"\x00") and frame.count(0) == 1
    assert p.decode_frame(frame[:-1]) == (p.SAMPLE, 200, body)
    for k in range(len(frame) - 1):  # every single-bit flip is caught (by COBS or the CRC)
        for bit in range(8):
            damaged = bytearray(frame[:-1])
            damaged[k] ^= 1 << bit
            if 0 in damaged:
                continue  # a new delimiter: the decoder sees two short frames instead
            with pytest.raises(p.FrameError):
                p.decode_frame(bytes(damaged))


def test_sample_codec_round_trip():
    body = struct.pack("<IIBBHH" + "HHh" * 4 + "QB", 1234, 99, p.STATE_CPG, p.REASON_RUNNING, 3, 450,
                       500, 1700, 2000, 600, 1450, 13000, 512, 1300, -2000, 1023, 1750, 16000, (1 << 63) | 5, 4)
    s = p.parse(p.SAMPLE, body)
    assert (s.tick, s.run_tick, s.state, s.overruns, s.late_us) == (1234, 99, p.STATE_CPG, 3, 450)
    assert s.adc == (500, 600, 512, 1023) and s.pulse_us == (1700, 1450, 1300, 1750)
    assert s.command_cdeg == (2000, 13000, -2000, 16000) and s.spikes == (1 << 63) | 5
    assert s.switches is None  # a v1 SAMPLE (47 bytes) carries no switches
    with pytest.raises(p.FrameError):
        p.parse(p.SAMPLE, body[:-1])
    # v2: the same body and one byte of switch bits (left foot and right shin closed)
    v2 = p.parse(p.SAMPLE, body + bytes([0b1001]))
    assert v2.switches == 0b1001 and v2.adc == s.adc and v2.spikes == s.spikes
    assert [name for k, name in enumerate(p.SWITCHES) if v2.switches >> k & 1] == ["left_foot", "right_shin"]
    with pytest.raises(p.FrameError):
        p.parse(p.SAMPLE, body + b"\x00\x00")
    with pytest.raises(p.FrameError):
        p.parse(0x99, b"")


def test_table_chunks_fit_one_frame():
    rows = np.arange(p.CHUNK_ROWS * 4, dtype=np.int16).reshape(-1, 4) - 100
    body = p.table_chunk_body(7, rows)
    assert len(body) <= p.MAX_BODY
    offset, n = struct.unpack("<HB", body[:3])
    assert (offset, n) == (7, p.CHUNK_ROWS)
    assert np.array_equal(np.frombuffer(body[3:], "<i2").reshape(-1, 4), rows)


def _c_constants() -> dict[str, int]:
    text = (REPO / "firmware" / "link" / "protocol.h").read_text()
    values = {m[0]: int(m[1], 0) for m in re.findall(r"#define\s+(\w+)\s+(0x[0-9A-Fa-f]+|\d+)u?\b", text)}
    values.update({m[0]: int(m[1], 0) for m in re.findall(r"\b([A-Z_]+)\s*=\s*(0x[0-9A-Fa-f]+|\d+)", text)})
    return values


def test_python_mirrors_the_firmware_header():
    c = _c_constants()
    assert c["LINK_PROTOCOL_VERSION"] == p.PROTOCOL_VERSION
    assert c["LINK_PROTOCOL_MIN_VERSION"] == p.PROTOCOL_MIN_VERSION
    assert (c["LINK_SAMPLE_V1_BYTES"], c["LINK_SAMPLE_V2_BYTES"]) == (47, 48)
    assert c["LINK_JOINTS"] == len(p.JOINTS)
    assert c["LINK_MAX_BODY"] == p.MAX_BODY and c["LINK_TICK_US"] == p.TICK_US
    assert c["LINK_WATCHDOG_TICKS"] == p.WATCHDOG_TICKS
    for name in ("HELLO", "HEARTBEAT", "SET_PARAM", "TABLE_BEGIN", "TABLE_CHUNK", "START", "STOP", "STREAM",
                 "ACK", "HELLO_REPLY", "SAMPLE", "ERROR", "BOOT"):
        assert c[f"MSG_{name}"] == getattr(p, name), name
    for name in ("ERR_COBS", "ERR_CRC", "ERR_WATCHDOG", "ERR_VERSION"):
        assert c[name] == getattr(p, name)
    assert {c[k] for k in c if k.startswith("ERR_")} == set(p.ERROR_NAMES)
    assert (c["LINK_PULSE_CENTRE_US"], c["LINK_PULSE_US_PER_DEG"]) == (p.PULSE_CENTRE_US, p.PULSE_US_PER_DEG)
    assert (c["LINK_PULSE_MIN_US"], c["LINK_PULSE_MAX_US"]) == (p.PULSE_MIN_US, p.PULSE_MAX_US)


def test_one_set_of_pulse_limits_the_hips_stops_at_the_nominal_mapping():
    """The link and the firmware export check pulses against the same limits, which are the hips'
    mechanical stops (+-90 deg about vertical, the link's LINK_MECH_*_CDEG) at 1500 us + 10 us/deg."""
    from cpg.firmware.export import ServoCalibration

    c = _c_constants()
    hip_lo, hip_hi = (v / 100 for v in (-9000, 9000))  # centidegrees -> deg, typed from the thesis' +-90 deg
    assert (p.PULSE_MIN_US, p.PULSE_MAX_US) == (1500 + 10 * hip_lo, 1500 + 10 * hip_hi) == (600, 2400)
    assert (ServoCalibration().min_us, ServoCalibration().max_us) == (p.PULSE_MIN_US, p.PULSE_MAX_US)
    assert c["LINK_PULSE_MIN_US"] == 600 and c["LINK_PULSE_MAX_US"] == 2400
    assert (c["LINK_ADC_CENTRE"], c["LINK_ADC_MAX"], c["LINK_ADC_SPAN_DEG"]) == (p.ADC_CENTRE, p.ADC_MAX, p.ADC_SPAN_DEG)


def test_adc_mapping_inverts_the_pot_model():
    # 10 bits over 270 deg: one count is 0.264 deg; the centre count is the neutral angle
    assert p.adc_to_deg(512, 1) == 135.0
    assert p.adc_to_deg(1023, 0) - p.adc_to_deg(0, 0) == pytest.approx(270.0)


def test_decoder_resynchronises_on_loop_url():
    """Frames through pyserial's loopback with garbage, cut frames and stray delimiters between them."""
    port = serial.serial_for_url("loop://", timeout=0.1)
    rng = np.random.default_rng(3)
    sent, stream = [], bytearray()
    for k in range(200):
        body = bytes(rng.integers(0, 256, int(rng.integers(0, 60)), dtype=np.uint8))
        frame = p.encode_frame(p.SAMPLE, k, body)
        kind = k % 5
        if kind == 1:  # garbage between frames, ending in a delimiter so it is its own (bad) frame
            stream += bytes(rng.integers(1, 256, 7, dtype=np.uint8)) + b"\x00"
        if kind == 2:  # a frame cut short (dropped bytes): it merges into nothing, only itself is lost
            stream += frame[: len(frame) // 2] + b"\x00"
            continue
        if kind == 3:
            stream += b"\x00\x00"  # empty frames are ignored
        stream += frame
        sent.append((p.SAMPLE, k, body))
    decoder = p.FrameDecoder()
    got = []
    for start in range(0, len(stream), 97):  # the loopback holds a few kB: write and read in turns
        port.write(bytes(stream[start:start + 97]))
        got += decoder.feed(port.read(port.in_waiting))
    assert got == sent
    assert decoder.bad_frames == 40 + 40  # the 40 garbage bursts and the 40 cut frames


def test_decoder_survives_an_endless_run_without_delimiter():
    decoder = p.FrameDecoder()
    assert decoder.feed(b"\x05" * 5000) == []
    frame = p.encode_frame(p.ACK, 1, b"abc")
    assert decoder.feed(b"\x00" + frame) == [(p.ACK, 1, b"abc")]
