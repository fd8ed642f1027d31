"""Check that the built book reads with no network: nothing is loaded from a remote host.

Scans every ``.html`` file under the build folder (default ``_build/html``) and the CSS
files it ships for

* ``<script src=...>``, ``<link href=...>`` (stylesheets, fonts, preloads, icons),
  ``<img src>``, ``<iframe src>``, ``<source src>``, ``<video>``/``<audio>`` sources;
* ``@import`` and ``url(...)`` in ``<style>`` blocks, ``style=`` attributes and CSS files;
* addresses of scripts, style sheets or fonts written into inline ``<script>`` blocks,
  where a loader could fetch them later (thebe, widget managers);

whose target is on another host (``http://``, ``https://`` or protocol-relative ``//``).
Plain links (``<a href>``) to the outside are fine: they are only followed on a click.
Also fails if a notebook figure was stored as SVG (``_images/*.svg``): figures are PNG.

Exits 1 and lists every offending reference, 0 if there is none.
"""

from __future__ import annotations

import argparse
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

REMOTE = re.compile(r"^\s*(?:https?:)?//", re.IGNORECASE)
CSS_URL = re.compile(r"""url\(\s*(['"]?)(?P<url>[^'")]+)\1\s*\)""", re.IGNORECASE)
CSS_IMPORT = re.compile(r"""@import\s+(?:url\()?\s*['"]?(?P<url>[^'");\s]+)""", re.IGNORECASE)
# Tags whose attribute makes the browser fetch something while the page loads.
LOADING_ATTRIBUTES = {
    "script": ("src",),
    "link": ("href",),
    "img": ("src", "srcset"),
    "iframe": ("src",),
    "source": ("src", "srcset"),
    "video": ("src", "poster"),
    "audio": ("src",),
    "embed": ("src",),
    "object": ("data",),
    "image": ("href", "xlink:href"),
    "use": ("href", "xlink:href"),
}
# <link rel=...> values that are metadata only and never fetched by a browser.
NON_FETCHING_REL = {"canonical", "alternate", "author", "license", "help", "search", "next", "prev"}
SCRIPT_RESOURCE = re.compile(
    r"""["'`](?P<url>(?:https?:)?//[^"'`\s]+?\.(?:m?js|css|woff2?|ttf|otf)(?:[?#][^"'`\s]*)?)["'`]""",
    re.IGNORECASE,
)


def css_urls(text: str) -> list[str]:
    return [m.group("url") for m in CSS_URL.finditer(text)] + [
        m.group("url") for m in CSS_IMPORT.finditer(text)
    ]


class RemoteFinder(HTMLParser):
    """Collects (line, description) for every remote resource a page would load."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.found: list[tuple[int, str]] = []
        self._in_style = False
        self._in_inline_script = False

    def _report(self, what: str) -> None:
        self.found.append((self.getpos()[0], what))

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = {name: value or "" for name, value in attrs}
        if tag == "style":
            self._in_style = True
        if tag == "script" and not values.get("src"):
            self._in_inline_script = True
        rels = set(values.get("rel", "").lower().split())
        for name in LOADING_ATTRIBUTES.get(tag, ()):
            value = values.get(name, "")
            if tag == "link" and rels and rels <= NON_FETCHING_REL:
                continue
            candidates = [part.split()[0] for part in value.split(",") if part.strip()]
            if name != "srcset":
                candidates = [value]
            for url in candidates:
                if REMOTE.match(url):
                    self._report(f"<{tag} {name}={url!r}>")
        for url in css_urls(values.get("style", "")):
            if REMOTE.match(url):
                self._report(f"style attribute url({url})")

    def handle_endtag(self, tag: str) -> None:
        if tag == "style":
            self._in_style = False
        if tag == "script":
            self._in_inline_script = False

    def handle_data(self, data: str) -> None:
        if self._in_inline_script:
            for match in SCRIPT_RESOURCE.finditer(data):
                self._report(f"inline <script> names {match.group('url')}")
        if self._in_style:
            for url in css_urls(data):
                if REMOTE.match(url):
                    self._report(f"<style> url({url})")


def check_html(path: Path) -> list[tuple[int, str]]:
    finder = RemoteFinder()
    finder.feed(path.read_text(encoding="utf-8", errors="replace"))
    finder.close()
    return finder.found


def check_css(path: Path) -> list[tuple[int, str]]:
    found = []
    for number, line in enumerate(
        path.read_text(encoding="utf-8", errors="replace").splitlines(), 1
    ):
        for url in css_urls(line):
            if REMOTE.match(url):
                found.append((number, f"url({url})"))
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("build", nargs="?", type=Path, default=Path("_build/html"))
    args = parser.parse_args(argv)
    if not (args.build / "index.html").is_file():
        print(f"{args.build}: no index.html; build the book first (make book)", file=sys.stderr)
        return 2

    pages = sorted(args.build.rglob("*.html"))
    sheets = sorted(args.build.rglob("*.css"))
    problems = []
    for path in pages:
        problems += [(path, line, what) for line, what in check_html(path)]
    for path in sheets:
        problems += [(path, line, what) for line, what in check_css(path)]
    for path in sorted((args.build / "_images").glob("*.svg")):
        problems.append((path, 0, "SVG figure (notebook figures must be PNG)"))

    for path, line, what in problems:
        print(f"{path}:{line}: {what}")
    if problems:
        print(f"check_offline: {len(problems)} remote or SVG reference(s) in {args.build}")
        return 1
    print(f"check_offline: {len(pages)} pages and {len(sheets)} style sheets load nothing remote")
    return 0


if __name__ == "__main__":
    sys.exit(main())
