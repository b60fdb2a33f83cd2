"""Errors a user can fix; the CLI prints them as one line instead of a traceback."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class UserError(Exception):
    """Bad input (file, value, option) described in one line that names the culprit."""


def read_yaml(path: str | Path, what: str, error: type[Exception] = UserError) -> Any:
    """Parse a YAML (or JSON) file; an unreadable or malformed file raises `error` naming file and line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise error(f"{path}: not valid YAML{at}: {getattr(exc, 'problem', None) or exc}") from None
