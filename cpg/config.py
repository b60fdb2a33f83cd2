"""The pipeline's one config file: validation against its JSON schema, and its hash (`cpg.record.config_hash`).

Validation happens before any rule runs; a bad value stops the run with one line that
names the key path (``stage1.max_generations``), the value and what was expected.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import jsonschema
import yaml

from .errors import UserError, read_yaml
from .record import config_hash  # noqa: F401  (one hash for the pipeline and its recordings)

DEFAULT_SCHEMA = Path(__file__).resolve().parents[1] / "workflow" / "schemas" / "config.schema.yaml"


def _key_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    return ".".join(parts) if parts else "(top level)"


def _describe(error: jsonschema.ValidationError) -> str:
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed))
        return f"unknown key(s) {', '.join(map(repr, extra))}; allowed: {', '.join(allowed)}"
    if error.validator == "required":
        return error.message
    return f"{error.instance!r} is not valid: {error.message.split(' is ', 1)[-1] if ' is ' in error.message else error.message}"


def validate_config(config: Mapping[str, Any], schema_path: str | Path = DEFAULT_SCHEMA, source: str = "config") -> None:
    """Raise `UserError` naming the first (deepest-path) problem, if any."""
    schema = yaml.safe_load(Path(schema_path).read_text())
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(dict(config)), key=lambda e: (list(map(str, e.absolute_path)), e.message))
    if errors:
        err = errors[0]
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        raise UserError(f"{source}: {_key_path(err)}: {_describe(err)}{more}")


def load_config(path: str | Path, schema_path: str | Path = DEFAULT_SCHEMA) -> dict[str, Any]:
    path = Path(path)
    config = read_yaml(path, "config")
    if not isinstance(config, dict):
        raise UserError(f"{path}: expected a mapping of sections")
    validate_config(config, schema_path, source=str(path))
    return config

