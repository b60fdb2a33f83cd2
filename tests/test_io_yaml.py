"""The YAML reader (`cpg.io.yaml`): what plain PyYAML gets wrong is refused or read as people mean it."""

from __future__ import annotations

import math

import pytest
import yaml

from cpg.errors import UserError
from cpg.io.yaml import MAX_DEPTH, parse_yaml, read_yaml
from cpg.model.network import NetworkError, load_network

GOOD = "neurons:\n  - {name: A, vthresh: 0.4, a: 10, b: 20, ginc: 0.015, d: -25.94, tau: 1.63}\n"


@pytest.mark.parametrize("text, expected", [
    ("1e-9", 1e-9), ("-1e9", -1e9), ("1e308", 1e308), ("+2E3", 2000.0), ("1.0e-9", 1e-9), ("5e0", 5.0),
    (".5e1", 5.0), ("1_000e-3", 1.0), ("3", 3), ("0.25", 0.25), ("-7", -7),
])
def test_numbers_in_any_spelling_are_numbers(text, expected):
    value = parse_yaml(f"x: {text}\n", "f.yaml", "file")["x"]
    assert value == expected and type(value) is type(expected)
    # the oracle: Python's own float()/int() reading of the same spelling
    assert value == (int(text) if isinstance(expected, int) else float(text.replace("_", "")))


def test_plain_pyyaml_reads_exponents_without_a_dot_as_strings():
    """Why the reader exists: YAML 1.1 (PyYAML) needs a dot in the mantissa."""
    assert yaml.safe_load("x: 1e-9")["x"] == "1e-9"
    assert parse_yaml("x: 1e-9", "f", "file")["x"] == 1e-9


@pytest.mark.parametrize("text", ["1e", "e5", "1e-", "abc", "1.2.3"])
def test_non_numbers_stay_strings(text):
    assert parse_yaml(f"x: {text}\n", "f", "file")["x"] == text


def test_quoted_exponent_stays_a_string():
    assert parse_yaml("x: '1e-9'\n", "f", "file")["x"] == "1e-9"


def test_overflowing_number_is_infinite_and_the_network_check_names_it(tmp_path):
    assert math.isinf(parse_yaml("x: 1e400", "f", "file")["x"])
    p = tmp_path / "n.yaml"
    p.write_text(GOOD.replace("a: 10", "a: 1e400"))
    with pytest.raises(NetworkError, match=r"n\.yaml: neuron 'A': field 'a' must be finite, got inf"):
        load_network(p)


def test_duplicate_key_names_both_lines(tmp_path):
    p = tmp_path / "n.yaml"
    p.write_text("h: 0.002\nneurons: []\nh: 0.001\n")
    with pytest.raises(UserError) as err:
        read_yaml(p, "network file")
    assert str(err.value) == f"{p}: not valid YAML at line 3, column 1: duplicate key 'h' (first given at line 1)"


def test_duplicate_key_inside_a_flow_mapping(tmp_path):
    p = tmp_path / "n.yaml"
    p.write_text(GOOD.replace("b: 20,", "b: 20, b: 30,"))
    with pytest.raises(NetworkError, match=r"n\.yaml: not valid YAML at line 2, column \d+: duplicate key 'b'"):
        load_network(p)


@pytest.mark.parametrize("text", ["[" * 100000 + "]" * 100000, "a:\n" + "".join(" " * k + "b:\n" for k in range(1, 3000))])
def test_too_deep_nesting_is_one_line_not_a_recursion_error(text):
    with pytest.raises(UserError, match=rf"not valid YAML at line \d+, column \d+: nested deeper than {MAX_DEPTH} levels"):
        parse_yaml(text, "deep.yaml", "file")


def test_nesting_up_to_the_limit_is_fine():
    depth = MAX_DEPTH - 1
    assert parse_yaml("[" * depth + "]" * depth, "f", "file") is not None


@pytest.mark.parametrize("data, fragment", [
    ("neurons: []\n".encode("utf-16"), "is UTF-16 (or another wide encoding), not UTF-8 text"),
    ("neurons: []\n".encode("utf-16-le"), "is UTF-16 (or another wide encoding), not UTF-8 text"),
    (b"h: 0.002\nname: caf\xe9\n", "line 2: network file is not UTF-8 text (byte 0xe9 at offset 18)"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "line 1: network file is not UTF-8 text (byte 0x89 at offset 0)"),
    (b"h: 0.002\nx: a\x00b\n", "line 2: network file contains a NUL byte"),
])
def test_bytes_that_are_not_utf8_text(tmp_path, data, fragment):
    p = tmp_path / "n.yaml"
    p.write_bytes(data)
    with pytest.raises(NetworkError) as err:
        load_network(p)
    assert str(err.value).startswith(f"{p}: ") and fragment in str(err.value) and "\n" not in str(err.value)


def test_utf8_with_a_byte_order_mark_is_read(tmp_path):
    p = tmp_path / "n.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert load_network(p).names == ["A"]


@pytest.mark.parametrize("text, fragment", [
    ("{[1, 2]: 3}", "a key must be a plain value, got list"),
    ("x: !!python/object/apply:os.system [echo]", "could not determine a constructor"),
    ("x: [1, 2\n", "not valid YAML at line 2"),
])
def test_other_malformed_yaml(text, fragment):
    with pytest.raises(UserError) as err:
        parse_yaml(text, "f.yaml", "file")
    assert fragment in str(err.value) and "\n" not in str(err.value)
