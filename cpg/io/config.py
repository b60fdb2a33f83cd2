"""The pipeline's config as a file format: read strictly, layered as Snakemake layers it, schema-checked.

The schema ships inside the package (``cpg/io/config.schema.yaml``). Every message is one line
naming where the bad value came from (``config/config.yaml``, a ``--configfile`` path, or
``--config``), its key path (``stage1.max_generations``), the value and what was expected.
`check_data_files` reads every input file the config names. This module knows no model: what a
schema cannot say about the stages (bounds ordered, windows inside runs, frequencies the step
can represent, run sizes) is checked by `cpg.protocols.config`, which the workflow calls.
"""

from __future__ import annotations

import functools
import os
import re
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import jsonschema

from cpg.errors import UserError
from cpg.io.yaml import FLOAT_PATTERN, read_yaml

DEFAULT_SCHEMA = Path(__file__).with_name("config.schema.yaml")
DEFAULT_CONFIG = "config/config.yaml"


def _key_path(error: jsonschema.ValidationError) -> str:
    parts = [str(p) for p in error.absolute_path]
    return ".".join(parts) if parts else "(top level)"


def _describe(error: jsonschema.ValidationError) -> str:
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed), key=str)
        return f"unknown key(s) {', '.join(map(repr, extra))}; allowed: {', '.join(allowed)}"
    if error.validator == "required":
        return error.message
    if error.validator == "not" and set(error.validator_value) == {"required", "description"}:
        keys = ", ".join(map(repr, error.validator_value["required"]))
        return f"key(s) {keys} not allowed here: {error.validator_value['description']}"
    return f"{error.instance!r} is not valid: {error.message.split(' is ', 1)[-1] if ' is ' in error.message else error.message}"


class Sources:
    """Where each key's value came from: the last of --config, --configfile files, the default file."""

    def __init__(self, layers: Sequence[tuple[str, Any]] = ()):
        self.layers = list(layers)  # (name, parsed mapping), lowest priority first

    def of(self, path: Sequence[Any]) -> str:
        for name, data in reversed(self.layers):
            node = data
            for part in path:
                if isinstance(node, Mapping) and part in node:
                    node = node[part]
                elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
                    node = node[part]
                else:
                    break
            else:
                return name
        return self.layers[-1][0] if self.layers else "config"


def config_error(sources: Sources | str, path: Sequence[Any], message: str) -> UserError:
    origin = sources if isinstance(sources, str) else sources.of(path)
    key = ".".join(map(str, path)) if path else "(top level)"
    return UserError(f"{origin}: {key}: {message}")


@functools.lru_cache(maxsize=4)
def _validator(schema_path: str, mtime_ns: int) -> jsonschema.Draft202012Validator:
    """The schema's validator, parsed once per file version."""
    return jsonschema.Draft202012Validator(read_yaml(schema_path, "config schema"))


@functools.lru_cache(maxsize=8)
def _cached_yaml(path: str, mtime_ns: int, size: int) -> Any:
    return read_yaml(path, "config")


def validate_schema(config: Mapping[str, Any], schema_path: str | Path = DEFAULT_SCHEMA,
                    source: str | Sources = DEFAULT_CONFIG) -> None:
    """The schema alone; raise `UserError` naming the first (deepest-path) problem."""
    validator = _validator(str(schema_path), Path(schema_path).stat().st_mtime_ns)
    errors = sorted(validator.iter_errors(dict(config)), key=lambda e: (list(map(str, e.absolute_path)), e.message))
    if errors:
        err = errors[0]
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        origin = source if isinstance(source, str) else source.of(list(err.absolute_path))
        raise UserError(f"{origin}: {_key_path(err)}: {_describe(err)}{more}")


def read_config(path: str | Path) -> dict[str, Any]:
    """One config file as a mapping of sections (not yet checked)."""
    path = Path(path)
    config = read_yaml(path, "config")
    if not isinstance(config, dict):
        raise UserError(f"{path}: expected a mapping of sections, got {type(config).__name__}")
    return config


# ------------------------------------------------------------------ the pipeline's layers


def _merge(base: dict[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Snakemake's merge (`update_config`): mappings merge key by key, anything else replaces."""
    for k, v in update.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            _merge(base[k], v)
        else:
            base[k] = _copy(v)
    return base


def _copy(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {k: _copy(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_copy(x) for x in v]
    return v


_INT = re.compile(r"^[-+]?[0-9]+$")
_DECIMAL = re.compile(r"^[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)$")


def _numbers(v: Any) -> Any:
    """--config values as numbers where they spell one (Snakemake passes some as strings: '1000.0', '1e-9')."""
    if isinstance(v, Mapping):
        return {k: _numbers(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_numbers(x) for x in v]
    if isinstance(v, str):
        text = v.strip().replace("_", "")
        if _INT.match(text):
            return int(text)
        if FLOAT_PATTERN.match(text) or _DECIMAL.match(text):
            return float(text)
    return v


def read_layers(default_path: str | Path = DEFAULT_CONFIG, configfiles: Iterable[str | Path] = (),
                overrides: Mapping[str, Any] | None = None) -> tuple[dict[str, Any], Sources]:
    """The config Snakemake runs with, re-read strictly and merged in Snakemake's order.

    Order (later wins): `default_path` (the Snakefile's ``configfile:``), each ``--configfile``
    in turn, then the ``--config`` key=value overrides. Returns the merged config and where each
    value came from.
    """
    layers: list[tuple[str, Any]] = []
    for path in [default_path, *configfiles]:
        path = Path(path)
        if not path.exists() and layers:
            raise UserError(f"{path}: config file not found")
        if not path.exists():
            continue
        stat = path.stat()
        data = _copy(_cached_yaml(str(path), stat.st_mtime_ns, stat.st_size))
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise UserError(f"{path}: expected a mapping of sections, got {type(data).__name__}")
        layers.append((str(path), data))
    if overrides:
        layers.append(("--config", _numbers(dict(overrides))))
    merged: dict[str, Any] = {}
    for _, data in layers:
        _merge(merged, data)
    return merged, Sources(layers)


#: The fraction of memory one planned run may need: of the machine's (`memory_bytes`, the pipeline config's size
#: checks) or of what is available now (`cpg simulate`, `cpg angles`).
MEMORY_FRACTION = 0.5


def memory_bytes() -> int:
    """The machine's physical memory (bytes); a conservative 4 GiB when it cannot be read."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 4 << 30


def _walk(value: Any, path: list[Any]):
    if isinstance(value, Mapping):
        for k, v in value.items():
            yield from _walk(v, path + [k])
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _walk(v, path + [i])
    else:
        yield path, value


def check_data_files(config: Mapping[str, Any], source: str | Sources = DEFAULT_CONFIG, under: str = "data") -> int:
    """Read every CSV/YAML input under `under` that the config names, before any job uses it.

    Catches what would otherwise fail inside a rule (with a traceback in its log): text that is
    not UTF-8, a malformed CSV, a header naming a column twice, broken YAML. Column and value
    checks stay with the readers that know the table. Returns the number of files checked.
    """
    checked = 0
    for path, value in _walk(config, []):
        if not isinstance(value, str) or not value.startswith(f"{under}/"):
            continue
        file = Path(value)
        if not file.is_file():
            continue
        if file.suffix not in (".csv", ".yaml", ".yml", ".json"):
            continue
        try:
            stat = file.stat()
            _check_file(str(file), stat.st_mtime_ns, stat.st_size)
        except UserError as exc:
            origin = source if isinstance(source, str) else source.of(path)
            raise UserError(f"{exc} (named by {origin}: {'.'.join(map(str, path))})") from None
        checked += 1
    return checked


@functools.lru_cache(maxsize=256)
def _check_file(path: str, mtime_ns: int, size: int) -> None:
    """Read one input file once per version (raises `UserError`)."""
    from cpg.io.tables import read_rows

    if path.endswith(".csv"):
        read_rows(path)
    else:
        read_yaml(path, "input file")
