"""Sphinx extension: every figure says what it shows and opens at full size.

A figure glued from a notebook (``{glue:figure}``) gets as its ``alt`` text the file name
of its PNG, a hash, unless the directive has an ``:alt:`` option. This extension gives
every figure's image without one the first sentence of the caption instead, and, with
``figure_alt_required = True`` in the Sphinx configuration, warns about each such figure
(the build treats warnings as errors), so that every figure carries its own description.

It also sets each figure's image to the column's width, which makes Sphinx wrap it in a
link to the full-size image (``html_scaled_image_link``): on a phone, where a figure at
the column's width is too small to read, a tap opens it at full size. The book's
style sheet (``book/_static/screen.css``) says so under the figure on small screens.
Enabled in ``_config.yml`` under ``sphinx: local_extensions``.
"""

from __future__ import annotations

import re
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)

#: The end of a caption's first sentence: a full stop, then a space and a capital or the end.
_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z(])")


def first_sentence(text: str) -> str:
    """The first sentence of a caption, whitespace collapsed."""
    text = " ".join(text.split())
    return _SENTENCE_END.split(text, maxsplit=1)[0]


def describe_figures(app: Sphinx, doctree: nodes.document) -> None:
    """Give each figure's image an alt text and the width that links it to full size."""
    for figure in doctree.findall(nodes.figure):
        captions = list(figure.findall(nodes.caption))
        for image in figure.findall(nodes.image):
            if not image.get("alt"):
                if app.config.figure_alt_required:
                    logger.warning("figure without :alt: text", location=figure)
                if captions:
                    image["alt"] = first_sentence(captions[0].astext())
            if not any(key in image for key in ("width", "height", "scale")):
                image["width"] = "100%"


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_config_value("figure_alt_required", False, "env")
    app.connect("doctree-read", describe_figures)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
