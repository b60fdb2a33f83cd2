"""Build the self-contained HTML report from the stages' fragments (jinja2 templates in reports/templates/).

Usage: python reports/build_report.py OUT.html PROVENANCE.json FRAGMENT.html...

Images and videos referenced by the fragments (paths relative to the repository root)
are inlined as data URIs, so the one file can be mailed or archived on its own. Every
comparison table of a fragment carries its rows and verdicts as JSON
(`cpg.reporting.comparison_table`); they become the scorecard at the top of the page,
each row linking to its section, and ``scorecard.json`` beside the report.
"""

from __future__ import annotations

import base64
import json
import mimetypes
import sys
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape
from markupsafe import Markup

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # run as a script from anywhere: the cpg package of this checkout
from cpg.reporting import VERDICTS, fmt  # noqa: E402

MEDIA_TAGS = {"img", "source", "video"}


@dataclass
class Fragment:
    """One stage's section: its anchor, title, the media it references and its scorecard rows."""

    path: Path
    html: str
    id: str = ""
    title: str = ""
    media: list[str] = field(default_factory=list)
    scorecard: list[dict] = field(default_factory=list)
    scorecard_blocks: list[str] = field(default_factory=list)  # the raw JSON, removed from the page once read


class _FragmentParser(HTMLParser):
    def __init__(self, fragment: Fragment) -> None:
        super().__init__(convert_charrefs=True)
        self.fragment = fragment
        self._in_h2 = self._in_card = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "section" and not self.fragment.id:
            self.fragment.id = attrs.get("id", "")
        elif tag == "h2" and not self.fragment.title:
            self._in_h2 = True
        elif tag in MEDIA_TAGS and attrs.get("src") and not attrs["src"].startswith("data:"):
            self.fragment.media.append(attrs["src"])
        elif tag == "script" and attrs.get("type") == "application/json" and "cpg-scorecard" in attrs.get("class", ""):
            self._in_card = True

    def handle_endtag(self, tag):
        if tag == "h2":
            self._in_h2 = False
        elif tag == "script":
            self._in_card = False

    def handle_data(self, data):
        if self._in_h2:
            self.fragment.title += data
        elif self._in_card:
            self.fragment.scorecard.extend(json.loads(data))
            self.fragment.scorecard_blocks.append(data)


def read_fragment(path: Path, root: Path) -> Fragment:
    fragment = Fragment(path=path, html=path.read_text())
    _FragmentParser(fragment).feed(fragment.html)
    if not fragment.id:
        raise SystemExit(f"report: {path} has no <section id=...>")
    for row in fragment.scorecard:
        if row.get("verdict") not in VERDICTS:
            raise SystemExit(f"report: {path}: scorecard row {row.get('quantity')!r} has verdict {row.get('verdict')!r}")
    for block in fragment.scorecard_blocks:
        fragment.html = fragment.html.replace(f'\n<script type="application/json" class="cpg-scorecard">{block}</script>', "")
    fragment.html = inline_media(fragment.html, fragment.media, root)
    return fragment


def inline_media(text: str, sources: list[str], root: Path) -> str:
    """Replace every ``src="path"`` the parser found with a data URI of that file."""
    import html

    for src in dict.fromkeys(sources):
        path = (root / src).resolve()
        if not path.is_file():
            raise SystemExit(f"report: image {src} referenced by a section does not exist")
        mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        data = base64.b64encode(path.read_bytes()).decode()
        text = text.replace(f'src="{html.escape(src)}"', f'src="data:{mime};base64,{data}"')
    return text


def scorecard(fragments: list[Fragment]) -> dict:
    """Rows (with their section), counts per verdict overall and per section."""
    rows = [{**row, "section_id": f.id, "section": f.title} for f in fragments for row in f.scorecard]
    per_section = [{"id": f.id, "title": f.title, **{v: sum(r["verdict"] == v for r in f.scorecard) for v in VERDICTS}}
                   for f in fragments if f.scorecard]
    counts = {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}
    return {"verdicts": list(VERDICTS), "counts": counts, "total": len(rows),
            "compared": len(rows) - counts["not comparable"], "sections": per_section, "rows": rows,
            "notable": [r for r in rows if r["verdict"] in ("missed", "beaten")]}


def environment() -> Environment:
    env = Environment(loader=FileSystemLoader(HERE / "templates"), autoescape=select_autoescape(["html", "j2"]),
                      undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["slug"] = lambda text: str(text).replace(" ", "-")
    env.filters["cell"] = lambda value: "–" if value is None else Markup(fmt(value))  # 4 significant digits
    return env


def build(out: Path, provenance: dict, fragments: list[Path], root: Path) -> dict:
    """Write the report to ``out`` and its scorecard to ``out``'s folder; returns the scorecard."""
    parsed = [read_fragment(Path(f), root) for f in fragments]
    card = scorecard(parsed)
    page = environment().get_template("report.html.j2").render(
        style=(HERE / "style.css").read_text(),
        sections=[{"id": f.id, "title": f.title, "html": f.html} for f in parsed],
        card=card, provenance=provenance,
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page)
    (out.parent / "scorecard.json").write_text(json.dumps(card, indent=1, ensure_ascii=False) + "\n")
    return card


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, prov, *fragments = argv
    card = build(Path(out), json.loads(Path(prov).read_text()), [Path(f) for f in fragments], Path.cwd())
    print(f"report: {out}: {card['total']} thesis results ({card['compared']} compared): "
          + ", ".join(f"{card['counts'][v]} {v}" for v in VERDICTS))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
