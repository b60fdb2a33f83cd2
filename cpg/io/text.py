"""Files as text: UTF-8 (a byte-order mark allowed) or a one-line error naming file and line."""

from __future__ import annotations

from pathlib import Path

from cpg.errors import UserError


def _line_of_byte(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


def read_text(path: str | Path, what: str, error: type[Exception] = UserError) -> str:
    """A file's content as UTF-8 text (a UTF-8 byte-order mark is allowed); anything else is refused."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if data[:2] in (b"\xff\xfe", b"\xfe\xff") or (len(data) >= 2 and b"\x00" in data[:2]):
        raise error(f"{path}: {what} is UTF-16 (or another wide encoding), not UTF-8 text; save it as UTF-8")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: line {_line_of_byte(data, exc.start)}: {what} is not UTF-8 text "
                    f"(byte 0x{data[exc.start]:02x} at offset {exc.start}); is it a binary file?") from None
    nul = text.find("\x00")
    if nul >= 0:
        raise error(f"{path}: line {text.count(chr(10), 0, nul) + 1}: {what} contains a NUL byte; is it a binary file?")
    return text
