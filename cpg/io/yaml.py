"""YAML (and JSON) files as people write them, read strictly: one-line errors naming file and line.

What a plain ``yaml.safe_load`` gets wrong, and what this reader does instead:

- bytes that are not UTF-8 text (a binary file, UTF-16 from a Windows editor) raised
  ``UnicodeDecodeError``: refused with the line of the first bad byte;
- YAML nested deeper than `MAX_DEPTH` levels ended in ``RecursionError``: refused;
- a key given twice silently kept the last value: refused, naming both lines;
- YAML 1.1 reads ``1e-9``, ``1e308`` and ``-1e9`` (no dot in the mantissa) as strings:
  here every decimal spelling with an exponent is a float, as in YAML 1.2 and JSON.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from cpg.errors import UserError
from cpg.io.text import read_text

#: Deeper nesting than any project file needs; beyond it the parser would exhaust the stack.
MAX_DEPTH = 64
FLOAT_PATTERN = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class _Loader(yaml.SafeLoader):
    """SafeLoader + YAML 1.2 exponent floats, duplicate-key and depth checks."""

    def compose_node(self, parent, index):  # noqa: D401 - pyyaml hook
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise yaml.composer.ComposerError(
                    None, None, f"nested deeper than {MAX_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"a key must be a plain value, got {type(key).__name__}",
                        key_node.start_mark) from None
                if first is not None:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given at line {first})", key_node.start_mark)
                seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", FLOAT_PATTERN, list("-+0123456789."))


def parse_yaml(text: str, source: str, what: str, error: type[Exception] = UserError) -> Any:
    """Parse YAML text with the strict loader; `source` names it in errors (a path, or ``--config``)."""
    try:
        loader = _Loader(text)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(f"{source}: not valid YAML{at}: {problem}") from None
    except RecursionError:  # a structure the depth limit did not see (should not happen)
        raise error(f"{source}: {what} is nested too deeply") from None


def read_yaml(path: str | Path, what: str, error: type[Exception] = UserError) -> Any:
    """Parse a YAML (or JSON) file; any problem raises `error` naming the file and line."""
    return parse_yaml(read_text(path, what, error), str(path), what, error)
