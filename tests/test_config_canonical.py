"""An off-grid Canonical frequency is refused by the dry run, naming what lacks it (issue 26 item 4).

Before, `canonical.frequencies_hz: [1.1]` passed `snakemake -n` and the application job failed after
the GA stages with "no row for 1.1 Hz"."""

from __future__ import annotations

import copy
import csv
from pathlib import Path

import pytest
import yaml

from cpg.errors import UserError
from cpg.protocols.config import validate_config

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def shipped():
    return yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def table15_frequencies() -> list[float]:
    with open(ROOT / "data" / "thesis" / "table15_canonical_filters.csv", newline="") as fh:
        return sorted({float(r["frequency_hz"]) for r in csv.DictReader(fh)})


def test_the_shipped_frequencies_pass(shipped):
    validate_config(shipped)


def test_a_frequency_without_table15_filters_is_refused(shipped):
    assert 1.25 not in table15_frequencies() and 1.25 in shipped["stage1"]["frequencies_hz"]
    bad = copy.deepcopy(shipped)
    bad["canonical"]["frequencies_hz"] = [1.0, 1.25]
    with pytest.raises(UserError, match=r"canonical\.frequencies_hz: 1\.25 Hz not in the filters table"):
        validate_config(bad)


def test_a_frequency_off_the_stage1_grid_is_refused_even_with_filters(shipped, tmp_path):
    filters = tmp_path / "filters.csv"  # table15 with a 1.1 Hz row: the stage tables still lack it
    rows = (ROOT / "data" / "thesis" / "table15_canonical_filters.csv").read_text().splitlines()
    filters.write_text("\n".join(rows + ["1.1,hip,15,1,160,0", "1.1,knee,15,2,160,0"]) + "\n")
    bad = copy.deepcopy(shipped)
    bad["canonical"].update(frequencies_hz=[1.1], filters_table=str(filters))
    assert 1.1 not in bad["stage1"]["frequencies_hz"]
    with pytest.raises(UserError, match=r"1\.1 Hz not in the stage-1 grid stage1\.frequencies_hz"):
        validate_config(bad)


def test_the_thesis_source_checks_the_thesis_tables(shipped, tmp_path):
    stage1 = tmp_path / "table12.csv"  # the thesis' table12 without its 1.5 Hz row
    kept = [r for r in (ROOT / "data" / "thesis" / "table12_stage1_frequency.csv").read_text().splitlines()
            if not r.startswith("1.50,")]
    stage1.write_text("\n".join(kept) + "\n")
    bad = copy.deepcopy(shipped)
    bad["canonical"].update(source="thesis", thesis_stage1_table=str(stage1))
    with pytest.raises(UserError, match=r"1\.5 Hz not in canonical\.thesis_stage1_table"):
        validate_config(bad)
