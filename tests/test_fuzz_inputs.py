"""Fuzz test (hypothesis): malformed network files and configs never give a traceback.

For every generated file: `cpg simulate` exits 0 (the mutation happened to be valid), 1 (bad
file) or 2 (bad usage); on an error stderr holds at most two lines, no "Traceback", and no
output file is left. Configs go through the check Snakemake runs before planning any job.
The examples are derandomised (the same inputs every run).
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpg.cli import main
from cpg.errors import UserError
from cpg.protocols.config import check_pipeline_config

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = yaml.safe_load((ROOT / "examples" / "half_centre.yaml").read_text())
CONFIG = ROOT / "config" / "config.yaml"
SHIPPED = yaml.safe_load(CONFIG.read_text())
FUZZ = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.text(max_size=8),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0, -1, 1e-12, 1e308, -1e308, 1e9, 0.5, 2.79]),
    st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


def paths(node, prefix=()):
    """Every key path of a nested mapping/list."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from paths(v, prefix + (i,))


@st.composite
def mutated(draw, base):
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        all_paths = [p for p in paths(data) if p]
        if not all_paths:
            break
        path = draw(st.sampled_from(all_paths))
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "delete":
            del parent[path[-1]]
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.one_of(st.text(max_size=6), st.integers()))] = draw(ODD_VALUES)
        else:
            parent[path[-1]] = draw(ODD_VALUES)
    text = yaml.safe_dump(data, sort_keys=False)
    damage = draw(st.sampled_from(["none", "none", "truncate", "bytes", "utf16", "duplicate_line", "deep"]))
    raw = text.encode()
    if damage == "truncate":
        raw = raw[: draw(st.integers(0, len(raw)))]
    elif damage == "bytes":
        k = draw(st.integers(0, len(raw)))
        raw = raw[:k] + draw(st.binary(min_size=1, max_size=4)) + raw[k:]
    elif damage == "utf16":
        raw = text.encode("utf-16")
    elif damage == "duplicate_line":
        lines = text.splitlines(keepends=True)
        k = draw(st.integers(0, len(lines) - 1))
        raw = "".join(lines[: k + 1] + [lines[k]] + lines[k + 1:]).encode()
    elif damage == "deep":
        raw = ("x: " + "[" * 500 + "]" * 500 + "\n").encode() + raw
    return raw


@FUZZ
@given(mutated(EXAMPLE))
def test_malformed_network_files(raw):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        net = tmp / "net.yaml"
        net.write_bytes(raw)
        out = tmp / "out"
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["simulate", str(net), "--duration", "0.1", "--out", str(out), "--no-record"])
        message = err.getvalue()
        assert code in (0, 1, 2), message
        assert "Traceback" not in message
        if code == 0:
            assert sorted(p.name for p in out.iterdir()) == ["spikes.csv"]
        else:
            assert 1 <= message.count("\n") <= 2, message
            assert not out.exists() or list(out.iterdir()) == [], list(out.iterdir())


@st.composite
def config_override(draw):
    """A --configfile overriding one section of the shipped config with a damaged copy of it."""
    section = draw(st.sampled_from(sorted(SHIPPED)))
    return draw(mutated({section: SHIPPED[section]}))


@FUZZ
@given(config_override())
def test_malformed_configs(raw):
    with tempfile.TemporaryDirectory() as tmp:
        mine = Path(tmp) / "mine.yaml"
        mine.write_bytes(raw)
        try:
            config = check_pipeline_config(CONFIG, [mine])
        except UserError as exc:
            message = str(exc)
            assert "\n" not in message and message.startswith((str(mine), str(CONFIG), "--config")), message
        else:
            assert isinstance(config, dict) and all(
                not (isinstance(v, float) and not math.isfinite(v)) for v in _leaves(config))


def _leaves(node):
    if isinstance(node, dict):
        for v in node.values():
            yield from _leaves(v)
    elif isinstance(node, list):
        for v in node:
            yield from _leaves(v)
    else:
        yield node
