"""Sphinx extension: the pages show the reader numbers and code, not the book's machinery.

Two things the notebooks need for their tests stay out of what a reader sees:

- the ``# NBVAL_CHECK_OUTPUT`` line that marks a cell whose output the tests compare is
  dropped from the cell's displayed source (the cell and its output stay);
- a number that a cell formats in exponent notation (``1.4e-02``, ``-1e+06``, ``0e+00``),
  whether glued into a sentence or printed in a table, reads in the prose as
  :func:`agv.prose.readable` writes it (``0.014``, ``−10⁶``, ``0``), with the significant
  digits the format gave; and a negative number written with a hyphen (``-0.038``) has a
  true minus sign (``−0.038``), as those do. Code, its printed output and mathematics are
  left as they are.

Enabled in ``_config.yml`` under ``sphinx: local_extensions``.
"""

from __future__ import annotations

import re
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx

from agv.prose import readable

#: The comment line that marks a checked cell (as nbval and tools/refresh_outputs.py read it).
MARKER = re.compile(r"^\s*#+\s*NBVAL_CHECK_OUTPUT\s*$")
#: A number in exponent notation, standing alone (not part of a word or a longer number).
EXPONENT_NUMBER = re.compile(r"(?<![\w.])([-−]?)(\d+(?:\.(\d+))?)[eE]([+-]?\d+)(?![\w.])")
#: A hyphen used as a minus sign: before a digit, not after a word, a number or a dash.
HYPHEN_MINUS = re.compile(r"(?<![\w.\-−])-(?=\.?\d)")
#: Nodes whose text is code, program output or mathematics, never prose.
_NOT_PROSE = (nodes.literal, nodes.literal_block, nodes.math, nodes.math_block, nodes.raw)


def without_marker(source: str) -> str:
    """A cell's source without the line that marks it for the tests."""
    return "\n".join(line for line in source.split("\n") if not MARKER.match(line))


def readable_numbers(text: str) -> str:
    """``text`` with every number in exponent notation written as :func:`readable` does,
    and every minus sign a true one."""

    def rewrite(match: re.Match[str]) -> str:
        sign, number, decimals, exponent = match.groups()
        value = float(f"{number}e{exponent}")
        significant = 1 + len(decimals or "")
        return readable(-value if sign else value, significant)

    return HYPHEN_MINUS.sub("−", EXPONENT_NUMBER.sub(rewrite, text))


def _is_prose(node: nodes.Node) -> bool:
    parent = node.parent
    while parent is not None:
        if isinstance(parent, _NOT_PROSE):
            return False
        parent = parent.parent
    return True


def clean_page(app: Sphinx, doctree: nodes.document, docname: str) -> None:
    """Drop the test markers from displayed code and write prose numbers readably."""
    for block in doctree.findall(nodes.literal_block):
        source = block.astext()
        if MARKER.match(source.split("\n", 1)[0]):
            cleaned = without_marker(source)
            block.rawsource = cleaned
            block.children = [nodes.Text(cleaned)]
    for text in list(doctree.findall(nodes.Text)):
        if text.parent is None:
            continue
        if not (EXPONENT_NUMBER.search(text) or HYPHEN_MINUS.search(text)) or not _is_prose(text):
            continue
        text.parent.replace(text, nodes.Text(readable_numbers(str(text))))


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("doctree-resolved", clean_page)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
