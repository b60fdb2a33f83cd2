"""The report in a real headless browser (Debian's chromium): screenshots at two widths, no sideways
scrolling from 800 to 1600 px, no word broken across lines in a table, every image decoded, nothing
loaded from outside the one file."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cpg.reporting import comparison_table, figure, html_table, paragraph, section  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("build_report", ROOT / "reports" / "build_report.py")
build_report = importlib.util.module_from_spec(spec)
sys.modules["build_report"] = build_report
spec.loader.exec_module(build_report)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
WIDTHS = (1600, 1280, 800)
# A host page showing the report in one iframe per width; after load it measures each
# and writes the result into the page, which --dump-dom prints (one browser run for all widths).
HOST = r"""<!DOCTYPE html><html><body>
{frames}
<script>
function measure(win) {{
  const document = win.document, doc = document.documentElement, view = doc.clientWidth;
  const poking = [...document.querySelectorAll("body *")].filter(el => {{
    if (el.closest(".table-wrap") && !el.classList.contains("table-wrap")) return false;  // scrolls inside its box
    return el.getBoundingClientRect().right > view + 0.5;
  }}).slice(0, 10).map(el => el.tagName + (el.className ? "." + el.className : "") + " " + Math.round(el.getBoundingClientRect().right));
  const wraps = [...document.querySelectorAll(".table-wrap")].map(w => ({{inner: w.scrollWidth, box: w.clientWidth}}));
  const images = [...document.images].map(i => ({{ok: i.complete && i.naturalWidth > 0, w: i.getBoundingClientRect().width}}));
  const cells = [...document.querySelectorAll("td")].map(td => [td.className, win.getComputedStyle(td).textAlign]);
  // a word laid out on more than one line has client rects at more than one height (a hyphen is a
  // legitimate break, so the parts of "left-aligned" count as words of their own)
  const broken = [];
  for (const cell of document.querySelectorAll("td, th")) {{
    const walker = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
    for (let node = walker.nextNode(); node; node = walker.nextNode()) {{
      for (const m of node.data.matchAll(/[^\s\-]+/g)) {{
        const range = document.createRange();
        range.setStart(node, m.index); range.setEnd(node, m.index + m[0].length);
        const tops = new Set([...range.getClientRects()].map(r => Math.round(r.top)));
        if (tops.size > 1) broken.push(m[0]);
      }}
    }}
  }}
  const overflowing = [...document.querySelectorAll("table")].filter(t => {{
    const box = t.closest(".table-wrap");
    return box ? win.getComputedStyle(box).overflowX !== "auto" && t.scrollWidth > box.clientWidth
               : t.getBoundingClientRect().right > view + 0.5;
  }}).map(t => t.className);
  return {{view, scroll: doc.scrollWidth, poking, wraps, images, cells, broken: broken.slice(0, 20), overflowing}};
}}
window.addEventListener("load", () => {{
  const out = document.createElement("pre");
  out.id = "measure";
  out.textContent = JSON.stringify(Object.fromEntries([...document.querySelectorAll("iframe")].map(f => [f.width, measure(f.contentWindow)])));
  document.body.appendChild(out);
}});
</script></body></html>"""


def chromium(*args: str, width: int) -> subprocess.CompletedProcess:
    return subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
         "--disable-dev-shm-usage", "--allow-file-access-from-files", f"--window-size={width},900", *args],
        capture_output=True, text=True, timeout=120,
    )


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """A report with the shapes that overflowed before: a stage-2-wide table, long notes, a wide figure."""
    if CHROMIUM is None:
        pytest.fail("chromium is not installed: tools/system-packages.txt lists it (make test installs it)")
    root = tmp_path_factory.mktemp("report")
    (root / "results" / "stage2").mkdir(parents=True)
    fig, ax = plt.subplots(figsize=(16, 4))  # 1760 px wide at the default 110 dpi below
    ax.plot(np.sin(np.linspace(0, 20, 400)))
    ax.set_title("combined controller: one network, both legs (right leg driven by the other half-centre neuron)")
    fig.savefig(root / "results" / "stage2" / "wide.png", dpi=110)
    plt.close(fig)
    rng = np.random.default_rng(0)
    wide = [{**{f"parameter_{k}_value": float(rng.normal() * 10.0 ** rng.integers(-6, 6)) for k in range(16)},
             "note": "a text column that has to stay readable and left-aligned"} for _ in range(12)]
    rows = [{"quantity": "max generations per feasible thesis-grid target", "thesis": 4, "ours": 3, "match": "yes",
             "better": "lower", "note": "infeasible at h = 2 ms (run to max generations): " + ", ".join(
                 f"sweep_{k} {k / 2:g} Hz/{15 * k} deg" for k in range(1, 12))},
            {"quantity": "table13 rows reproducing", "thesis": "20/20", "ours": "3/20", "match": "no"},
            {"quantity": "stride time", "thesis": "not stated", "ours": 1.2160000001, "unit": "s"}]
    # the physics table's shape: many narrow columns of words, which used to break mid-letter at 800 px
    gaits = [{"gait": f"Canonical {f} Hz", "pole": "locked", "walks": "yes", "fell": "no", "strides": 20,
              "alternating": "yes", "flight %": 3.2, "kinematic need %": 1.0, "hops": "no", "scuffs": 4,
              "speed / ideal": 0.93, "cost of transport": 2.25, "tracking RMS hip (deg)": 3.1,
              "tracking RMS knee (deg)": 7.7} for f in (0.5, 1, 1.5, 2, 2.5, 3)]
    frag = root / "results" / "stage2" / "section.html"
    frag.write_text(section("stage2", "Stage 2: evolving the hip-to-knee phase",
                            paragraph("results/stage2/a_very_long_file_name_without_any_break_" * 4),
                            comparison_table(rows), figure("results/stage2/wide.png", "a figure wider than the page"),
                            html_table(wide, caption="sweep (results/stage2/sweep.csv)"),
                            html_table(gaits, caption="verdict", good={"fell": "no", "hops": "no"})))
    out = root / "report" / "index.html"
    build_report.build(out, {"git_commit": "f" * 40, "config_sha256": "0123456789abcdef" * 4}, [frag], root)
    return out


@pytest.fixture(scope="module")
def measured(report) -> dict[int, dict]:
    """Layout of the report at every width in `WIDTHS`, measured by the browser."""
    host = report.with_name("measure.html")
    frames = "\n".join(f'<iframe width="{w}" height="900" style="border:0" src="{report.name}"></iframe>' for w in WIDTHS)
    host.write_text(HOST.format(frames=frames))
    done = chromium("--dump-dom", host.as_uri(), width=sum(WIDTHS) + 50)
    assert done.returncode == 0, done.stderr[-2000:]
    found = re.search(r'<pre id="measure">(.*?)</pre>', done.stdout, re.S)
    assert found, done.stdout[-2000:]
    text = found.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    return {int(w): m for w, m in json.loads(text).items()}


def test_report_is_one_file(report):
    page = report.read_text()
    sources = re.findall(r'\b(?:src|href)="([^"]*)"', page)
    assert sources and all(s.startswith(("data:", "#")) for s in sources), [s[:60] for s in sources if not s.startswith(("data:", "#"))]
    assert "<link" not in page and "@import" not in page


@pytest.mark.parametrize("width", WIDTHS)
def test_no_sideways_scrolling_and_every_image_shows(measured, width):
    m = measured[width]
    assert m["view"] == width
    assert m["scroll"] <= m["view"], f"page is {m['scroll']} px wide in a {width} px window: {m['poking']}"
    assert m["poking"] == []
    assert any(w["inner"] > w["box"] for w in m["wraps"])  # the wide table scrolls inside its own box
    assert all(w["box"] <= width for w in m["wraps"])
    assert m["images"] and all(i["ok"] and i["w"] <= width for i in m["images"])
    aligned = {cls: align for cls, align in m["cells"]}
    assert aligned.get("num") == "right" and aligned.get("") == "left"  # numbers right, text (notes) left
    assert m["broken"] == [], f"words broken across lines at {width} px: {m['broken']}"
    assert m["overflowing"] == [], f"tables wider than their box and not scrolling at {width} px: {m['overflowing']}"


@pytest.mark.parametrize("width", WIDTHS)
def test_screenshot(report, width):
    shot = report.with_name(f"screenshot_{width}.png")
    done = chromium(f"--screenshot={shot}", report.as_uri(), width=width)
    assert done.returncode == 0 and shot.is_file(), done.stderr[-2000:]
    pixels = mpimg.imread(shot)
    assert pixels.shape[1] == width and pixels.shape[0] == 900
    assert pixels[..., :3].std() > 0.05  # text and tables drawn, not a blank page
