"""Measure the contrast of every piece of text in the built pages, in both colour schemes.

Each page of ``_build/html`` is loaded in headless Chromium with a small script that, for
every element of the article holding text, computes its colour against the background it
is drawn on (opacity and translucent backgrounds blended in) and the WCAG 2 contrast
ratio, ``(L1 + 0.05) / (L2 + 0.05)`` of the relative luminances. Text under 4.5:1, the
level for normal text, is listed with its page, scheme, ratio, element and the start of its
text. The figures' own pixels are not text and are not measured.

Usage, after ``make book`` (needs Chromium; ``CHROMIUM`` names the binary)::

    .venv/bin/python tools/check_contrast.py _build/html [--width 420]

Exits with 1 if any text is under 4.5:1.
"""

from __future__ import annotations

import argparse
import html
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

MINIMUM = 4.5

PROBE = r"""
<script>
(function () {
  function parse(c) {
    const m = c.match(/rgba?\(([^)]+)\)/);
    if (!m) return null;
    const p = m[1].split(',').map(Number);
    return {r: p[0], g: p[1], b: p[2], a: p.length > 3 ? p[3] : 1};
  }
  function lum(c) {
    const f = v => {
      v /= 255;
      return v <= 0.03928 ? v / 12.92 : Math.pow((v + 0.055) / 1.055, 2.4);
    };
    return 0.2126 * f(c.r) + 0.7152 * f(c.g) + 0.0722 * f(c.b);
  }
  function blend(t, b) {
    const mix = (x, y) => x * t.a + y * (1 - t.a);
    return {r: mix(t.r, b.r), g: mix(t.g, b.g), b: mix(t.b, b.b), a: 1};
  }
  function background(n) {
    const layers = [];
    for (; n && n.nodeType === 1; n = n.parentElement) {
      const c = parse(getComputedStyle(n).backgroundColor);
      if (c && c.a > 0) { layers.push(c); if (c.a >= 1) break; }
    }
    let base = {r: 255, g: 255, b: 255, a: 1};
    if (layers.length && layers[layers.length - 1].a >= 1) base = layers.pop();
    for (let i = layers.length - 1; i >= 0; i--) base = blend(layers[i], base);
    return base;
  }
  // Colours change with a transition when the scheme is switched: measure the end state.
  const still = document.createElement('style');
  still.textContent = '* { transition: none !important; }';
  document.head.appendChild(still);
  const hasText = e => [...e.childNodes].some(t => t.nodeType === 3 && t.textContent.trim());
  const out = [];
  for (const theme of ['light', 'dark']) {
    document.documentElement.dataset.theme = theme;
    document.documentElement.dataset.mode = theme;
    const seen = {};
    for (const e of document.querySelectorAll('main *')) {
      if (!hasText(e) || e.closest('svg, title')) continue;
      const cs = getComputedStyle(e);
      if (cs.display === 'none' || cs.visibility === 'hidden') continue;
      let opacity = 1;
      for (let n = e; n && n.nodeType === 1; n = n.parentElement) {
        opacity *= Number(getComputedStyle(n).opacity);
      }
      const bg = background(e), fg = parse(cs.color);
      fg.a *= opacity;
      const a = lum(blend(fg, bg)), b = lum(bg);
      const ratio = (Math.max(a, b) + 0.05) / (Math.min(a, b) + 0.05);
      const key = e.tagName + '.' + e.className + ' ' + cs.color;
      if (ratio < MINIMUM && !seen[key]) {
        seen[key] = 1;
        const text = e.textContent.trim().slice(0, 40);
        out.push([theme, ratio.toFixed(2), key, text].join('\t'));
      }
    }
  }
  const pre = document.createElement('pre');
  pre.id = 'contrast-out';
  pre.textContent = out.length ? out.join('\n') : 'OK';
  document.body.appendChild(pre);
})();
</script>
""".replace("MINIMUM", str(MINIMUM))


def chromium() -> str:
    """The Chromium binary: ``$CHROMIUM``, or the first of the usual names on the path."""
    for name in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    raise SystemExit("check_contrast: no Chromium found (set CHROMIUM)")


def measure(page: Path, browser: str, width: int) -> list[str]:
    """The text of ``page`` under the minimum, one line per distinct element and colour."""
    source = page.read_text(encoding="utf-8")
    if "<main" not in source:  # a redirect, such as index.html
        return []
    probe = page.with_name(f"_contrast_probe_{page.name}")
    probe.write_text(source.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    try:
        with tempfile.TemporaryDirectory() as profile:
            result = subprocess.run(
                [browser, "--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
                 f"--window-size={width},900", "--dump-dom", probe.as_uri()],
                capture_output=True, text=True, timeout=120, check=False,
            )  # fmt: skip
    finally:
        probe.unlink()
    found = re.search(r'<pre id="contrast-out"[^>]*>(.*?)</pre>', result.stdout, re.DOTALL)
    if found is None:
        return ["the probe did not run"]
    text = html.unescape(found.group(1)).strip()
    return [] if text == "OK" else text.splitlines()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("html", type=Path, help="the built book, e.g. _build/html")
    parser.add_argument("--width", type=int, default=1400, help="window width, px")
    args = parser.parse_args()
    browser = chromium()
    failures = 0
    for page in sorted(args.html.resolve().rglob("*.html")):
        if "_static" in page.parts or page.name in ("genindex.html", "search.html"):
            continue
        for line in measure(page, browser, args.width):
            failures += 1
            print(f"{page.relative_to(args.html.resolve())}\t{line}")
    print(f"check_contrast: {failures} text styles under {MINIMUM}:1", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
