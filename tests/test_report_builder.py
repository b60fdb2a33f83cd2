"""The report builder inlines images and fails loudly on a missing one."""

from __future__ import annotations

import base64
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("build_report", ROOT / "reports" / "build_report.py")
build_report = importlib.util.module_from_spec(spec)
spec.loader.exec_module(build_report)

from cpg.reporting import comparison_table, figure, section  # noqa: E402

PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg=="
)


def test_report_is_self_contained(tmp_path):
    (tmp_path / "results" / "s").mkdir(parents=True)
    (tmp_path / "results" / "s" / "fig.png").write_bytes(PNG)
    frag = tmp_path / "results" / "s" / "section.html"
    frag.write_text(section("s", "Stage S", figure("results/s/fig.png", "a pixel"),
                            comparison_table([{"quantity": "f", "thesis": 0.5, "ours": 0.519, "unit": "Hz", "match": "yes"}])))
    out = tmp_path / "index.html"
    build_report.build(out, {"commit": "abc"}, [frag], tmp_path)
    page = out.read_text()
    assert "data:image/png;base64," + base64.b64encode(PNG).decode() in page
    assert 'src="results/' not in page
    assert '<a href="#s">Stage S</a>' in page and "abc" in page
    assert "<td>0.519</td>" in page


def test_missing_image_is_an_error(tmp_path):
    frag = tmp_path / "section.html"
    frag.write_text(section("s", "S", figure("results/nope.png")))
    with pytest.raises(SystemExit, match="results/nope.png"):
        build_report.build(tmp_path / "i.html", {}, [frag], tmp_path)
