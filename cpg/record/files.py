"""Atomic outputs: write under a temporary name beside the target, rename when complete.

A reader never sees half a recording: until `AtomicFile.commit` the final path either
does not exist or still holds the previous complete file; `discard` (an exception or
Ctrl-C inside the recorder) removes the temporary file.
"""

from __future__ import annotations

import os
from pathlib import Path

from cpg.errors import UserError


class AtomicFile:
    """A target path and the hidden temporary ``.<name>.<pid>.partial`` written in its place."""

    def __init__(self, path: str | Path, what: str) -> None:
        self.path = Path(path)
        self.what = what
        parent = self.path.parent
        if not parent.is_dir():
            problem = "is not a directory" if parent.exists() else "does not exist"
            raise UserError(f"{self.path}: cannot write {what} (directory {parent} {problem}; create it first)")
        if self.path.is_dir():
            raise UserError(f"{self.path}: cannot write {what} (Is a directory)")
        self.partial = parent / f".{self.path.name}.{os.getpid()}.partial"

    def open(self):
        """The temporary file opened "wb"; an OSError becomes a one-line `UserError`."""
        try:
            return open(self.partial, "wb")
        except OSError as exc:
            raise UserError(f"{self.path}: cannot write {self.what} ({exc.strerror or exc})") from None

    def touch(self) -> None:
        self.open().close()

    def commit(self) -> None:
        try:
            os.replace(self.partial, self.path)
        except OSError as exc:
            self.discard()
            raise UserError(f"{self.path}: cannot write {self.what} ({exc.strerror or exc})") from None

    def discard(self) -> None:
        try:
            self.partial.unlink()
        except FileNotFoundError:
            pass
