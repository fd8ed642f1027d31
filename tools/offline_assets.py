"""Sphinx extension: keep remote loaders out of the built pages.

Jupyter Book always loads ``sphinx_thebe``, which writes the address of the thebe bundle
on a CDN into every page (``const THEBE_JS_URL = "https://unpkg.com/..."``) and loads
``sphinx-thebe.js`` to fetch it when a launch button is pressed. The book has no launch
buttons and must read offline, so both are dropped from every page here. Enabled in
``_config.yml`` under ``sphinx: local_extensions``; ``tools/check_offline.py`` checks
the result.
"""

from __future__ import annotations

from typing import Any

from sphinx.application import Sphinx

DROPPED_SCRIPTS = ("sphinx-thebe.js",)
DROPPED_BODIES = ("THEBE_JS_URL",)


def _keep(script: Any) -> bool:
    filename = str(getattr(script, "filename", script) or "")
    body = str(getattr(script, "attributes", {}).get("body", ""))
    if any(filename.endswith(name) for name in DROPPED_SCRIPTS):
        return False
    return not any(marker in body for marker in DROPPED_BODIES)


def drop_remote_loaders(
    app: Sphinx, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    if "script_files" in context:
        context["script_files"] = [s for s in context["script_files"] if _keep(s)]


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("html-page-context", drop_remote_loaders, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
