"""Build the self-contained HTML report from the stages' fragments.

Usage: python reports/build_report.py OUT.html PROVENANCE.json FRAGMENT.html...
Images referenced by the fragments (paths relative to the repository root) are
inlined as data URIs, so the one file can be mailed or archived on its own.
"""

from __future__ import annotations

import base64
import html
import json
import mimetypes
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
IMG = re.compile(r'(<img\b[^>]*?\bsrc=")([^"]+)(")')


def inline_images(fragment: str, root: Path) -> str:
    def repl(match: re.Match) -> str:
        src = match.group(2)
        if src.startswith("data:"):
            return match.group(0)
        path = (root / html.unescape(src)).resolve()
        if not path.is_file():
            raise SystemExit(f"report: image {src} referenced by a section does not exist")
        mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        data = base64.b64encode(path.read_bytes()).decode()
        return f"{match.group(1)}data:{mime};base64,{data}{match.group(3)}"

    return IMG.sub(repl, fragment)


def build(out: Path, provenance: dict, fragments: list[Path], root: Path) -> None:
    sections = [inline_images(Path(f).read_text(), root) for f in fragments]
    toc = []
    for text in sections:
        m = re.search(r'<section id="([^"]+)">\s*<h2>(.*?)</h2>', text, re.S)
        if m:
            toc.append(f'<li><a href="#{m.group(1)}">{m.group(2)}</a></li>')
    prov_rows = "".join(
        f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>" for k, v in provenance.items()
    )
    template = (HERE / "template.html").read_text()
    page = (
        template.replace("{{style}}", (HERE / "style.css").read_text())
        .replace("{{toc}}", "\n".join(toc))
        .replace("{{sections}}", "\n".join(sections))
        .replace("{{provenance}}", prov_rows)
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page)


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, prov, *fragments = argv
    build(Path(out), json.loads(Path(prov).read_text()), [Path(f) for f in fragments], Path.cwd())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
