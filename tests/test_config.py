"""The pipeline config: the shipped file validates; bad values are named by key path."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from cpg.protocols.config import load_config, validate_config
from cpg.record import config_hash
from cpg.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "config.yaml"


@pytest.fixture()
def config():
    return yaml.safe_load(CONFIG.read_text())


def test_shipped_config_is_valid(config):
    validate_config(config)


@pytest.mark.parametrize(
    "edit, expected",
    [
        (lambda c: c.update(bogus=1), "(top level): unknown key(s) 'bogus'"),
        (lambda c: c.pop("seed"), "'seed' is a required property"),
        (lambda c: c.update(seed=-3), "seed: -3 is not valid"),
        (lambda c: c.update(seed="seven"), "seed: 'seven' is not valid"),
        (lambda c: c["recording"].update(periods=0), "recording.periods: 0 is not valid"),
        (lambda c: c["report"].update(sections=["gait", "nonsense"]), "report.sections.1: 'nonsense' is not valid"),
        (lambda c: c["canonical"].update(phase_deg=360), "canonical.phase_deg: 360 is not valid"),
        (lambda c: c["canonical"].update(phase_deg=-1), "canonical.phase_deg: -1 is not valid"),
        (lambda c: c["half_centre"]["table07"].pop("steady_tolerance"), "'steady_tolerance' is a required property"),
    ],
)
def test_bad_config_names_the_key(config, edit, expected):
    bad = copy.deepcopy(config)
    edit(bad)
    with pytest.raises(UserError) as info:
        validate_config(bad, source="cfg.yaml")
    message = str(info.value)
    assert message.startswith("cfg.yaml: ")
    assert expected in message
    assert "\n" not in message


def test_load_config_rejects_broken_yaml(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("seed: [1, 2\n")
    with pytest.raises(UserError, match="not valid YAML"):
        load_config(path)


def test_config_hash_ignores_key_order_but_not_values(config):
    reordered = dict(reversed(list(config.items())))
    assert config_hash(reordered) == config_hash(config)
    changed = copy.deepcopy(config)
    changed["seed"] += 1
    assert config_hash(changed) != config_hash(config)


def test_snakemake_stops_on_bad_config_with_the_key(tmp_path):
    bad = yaml.safe_load(CONFIG.read_text())
    bad["recording"]["periods"] = -1
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    snakemake = Path(sys.executable).with_name("snakemake")
    out = subprocess.run(
        [str(snakemake), "-n", "--configfile", str(path)], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert out.returncode != 0
    assert "recording.periods: -1 is not valid" in out.stdout + out.stderr
