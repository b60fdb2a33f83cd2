"""The report builder: jinja2 page, inlined media, the scorecard gathered from the sections' comparison tables."""

from __future__ import annotations

import base64
import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("build_report", ROOT / "reports" / "build_report.py")
build_report = importlib.util.module_from_spec(spec)
sys.modules["build_report"] = build_report  # dataclasses look their module up there
spec.loader.exec_module(build_report)

from cpg.reporting import VERDICTS, comparison_table, figure, html_table, section, verdict  # noqa: E402

PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg=="
)


def write_fragment(root: Path, stage: str, *parts: str) -> Path:
    path = root / "results" / stage / "section.html"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(section(stage, f"Stage {stage}", *parts))
    return path


def test_report_is_self_contained(tmp_path):
    (tmp_path / "results" / "s").mkdir(parents=True)
    (tmp_path / "results" / "s" / "fig.png").write_bytes(PNG)
    (tmp_path / "results" / "s" / "walk.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42")
    frag = write_fragment(tmp_path, "s", figure("results/s/fig.png", "a pixel"), figure("results/s/walk.mp4", "a walk"),
                          comparison_table([{"quantity": "f", "thesis": 0.5, "ours": 0.519, "unit": "Hz", "match": "yes"}]))
    out = tmp_path / "report" / "index.html"
    build_report.build(out, {"commit": "abc"}, [frag], tmp_path)
    page = out.read_text()
    assert "data:image/png;base64," + base64.b64encode(PNG).decode() in page
    assert 'src="data:video/mp4;base64,' in page
    assert 'src="results/' not in page
    assert '<a href="#s">Stage s</a>' in page and "abc" in page
    assert '<td class="num">0.519</td>' in page


def test_missing_image_is_an_error(tmp_path):
    frag = tmp_path / "section.html"
    frag.write_text(section("s", "S", figure("results/nope.png")))
    with pytest.raises(SystemExit, match="results/nope.png"):
        build_report.build(tmp_path / "i.html", {}, [frag], tmp_path)


@pytest.mark.parametrize("row, expected", [
    ({"match": "yes", "thesis": "7/7", "ours": "7/7"}, "met"),
    ({"match": "no", "thesis": 3, "ours": 1, "better": "lower"}, "missed"),
    ({"match": "yes", "thesis": 3, "ours": 2, "better": "lower"}, "beaten"),
    ({"match": "yes", "thesis": 3, "ours": 3, "better": "lower"}, "met"),  # equal is met, not beaten
    ({"match": "yes", "thesis": 0.9, "ours": 0.95, "better": "higher"}, "beaten"),
    ({"match": "yes", "thesis": "13 / 4", "ours": "13 / 4", "better": "lower"}, "met"),  # text: no order
    ({"thesis": "fires", "ours": 12}, "not comparable"),
    ({"thesis": "–", "ours": 8.2, "match": "yes"}, "not comparable"),  # a goal of this project, not a thesis number
    ({"match": "no", "thesis": 1, "verdict": "not comparable"}, "not comparable"),  # the section's own word wins
])
def test_verdict_of_a_comparison_row(row, expected):
    assert verdict({"quantity": "q", **row}) == expected


def test_scorecard_counts_every_comparison_row_and_links_to_its_section(tmp_path):
    a = write_fragment(tmp_path, "stage_a", comparison_table([
        {"quantity": "frequencies met", "thesis": "7/7", "ours": "7/7", "match": "yes"},
        {"quantity": "max generations", "thesis": 3, "ours": 2, "match": "yes", "better": "lower"},
        {"quantity": "reproducing rows", "thesis": "7/7", "ours": "2/7", "match": "no"},
    ]))
    b = write_fragment(tmp_path, "stage_b", html_table([{"x": 1}]), comparison_table([
        {"quantity": "lag </script> <b>", "thesis": "about 90", "ours": 88.5, "unit": "deg"},  # markup in a row is text
        {"quantity": "MSE", "thesis": 2.1, "ours": 1.0, "match": "yes", "better": "lower"},
    ], caption="second"))
    out = tmp_path / "report" / "index.html"
    card = build_report.build(out, {}, [a, b], tmp_path)
    assert card["total"] == 5
    assert card["counts"] == {"met": 1, "beaten": 2, "missed": 1, "not comparable": 1}
    assert json.loads((tmp_path / "report" / "scorecard.json").read_text()) == card
    assert [(s["id"], s["beaten"]) for s in card["sections"]] == [("stage_a", 1), ("stage_b", 1)]
    page = out.read_text()
    # the scorecard comes before the first section, its rows link to their sections
    assert page.index('id="scorecard"') < page.index('<section id="stage_a">')
    # per-section counts, the miss and the beat among "misses and beats", 3 rows in the full list, contents
    assert page.count('<a href="#stage_a">Stage stage_a</a>') == 1 + 2 + 3 + 1
    assert "lag &lt;/script&gt; &lt;b&gt;" in page and "<b>\"" not in page
    # the not-comparable row is not counted as compared; the full list is collapsed, misses and beats shown
    assert card["compared"] == 4 and "<strong>2</strong> beaten" in page and "of 4 results compared" in page
    assert [r["quantity"] for r in card["notable"]] == ["max generations", "reproducing rows", "MSE"]
    assert "<details>" in page and "<details open" not in page and "Misses and beats (3)" in page
    assert set(VERDICTS) == set(card["counts"])


def test_wide_tables_scroll_inside_the_page_and_text_is_left_aligned():
    html = html_table([{"note": "a long text", "value": 1.5, "count": 3, "flag": "yes"}])
    assert html.startswith('<div class="table-wrap">') and html.endswith("</div>")
    assert '<th>note</th><th class="num">value</th><th class="num">count</th><th>flag</th>' in html
    assert '<td>a long text</td><td class="num">1.5</td><td class="num">3</td><td class="ok">yes</td>' in html
    css = (ROOT / "reports" / "style.css").read_text()
    assert ".table-wrap { max-width: 100%; overflow-x: auto;" in css


def test_scorecard_rounds_numbers_to_four_significant_digits(tmp_path):
    a = write_fragment(tmp_path, "stage_a", comparison_table([
        {"quantity": "first cycle", "thesis": 0.5, "ours": 0.5091649694501018, "unit": "Hz", "match": "no"}]))
    out = tmp_path / "report" / "index.html"
    card = build_report.build(out, {}, [a], tmp_path)
    page = out.read_text()
    assert card["rows"][0]["ours"] == 0.5091649694501018  # the JSON keeps every digit
    assert "<td>0.5092</td>" in page and "0.50916" not in page


@pytest.mark.parametrize("good, expected", [
    (None, ["ok", "bad"]),  # yes is good news unless the column says otherwise
    ({"fell": "no"}, ["bad", "ok"]),
    ({"fell": None}, ["neutral", "neutral"]),  # expected either way: not coloured
])
def test_yes_no_cells_are_coloured_by_their_column_meaning(good, expected):
    html = html_table([{"fell": "yes"}, {"fell": "no"}], good=good)
    assert [c for c in ("ok", "bad", "neutral") for _ in range(html.count(f'<td class="{c}">'))] == sorted(
        expected, key=("ok", "bad", "neutral").index)
    assert html.index(f'<td class="{expected[0]}">yes') < html.index(f'<td class="{expected[1]}">no')


def test_a_meaning_for_a_missing_column_is_refused():
    with pytest.raises(ValueError, match="falls"):
        html_table([{"fell": "no"}], good={"falls": "no"})
