"""The book's reader-view extension: no test markers in code, no exponent notation in prose."""

import sys
from pathlib import Path

from docutils import nodes
from docutils.frontend import get_default_settings
from docutils.parsers.rst import Parser
from docutils.utils import new_document

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import reader_view


def page(*children):
    document = new_document("test", get_default_settings(Parser))
    document.extend(children)
    return document


def test_numbers_in_exponent_notation_read_as_numbers_with_their_significant_digits():
    text = "within 1.4e-02 rad, -1e+06 steps, 0e+00 misses and 2.50e-15 m"
    assert reader_view.readable_numbers(text) == (
        "within 0.014 rad, −10⁶ steps, 0 misses and 2.5 × 10⁻¹⁵ m"
    )


def test_a_hyphen_before_a_number_becomes_a_minus_sign_but_not_inside_words_or_ranges():
    text = "reads -0.038 rad/s, (-3.142 and 3.142), by -.5; seeds 0-19, x-1, 2026-12-18, k-th"
    assert reader_view.readable_numbers(text) == (
        "reads −0.038 rad/s, (−3.142 and 3.142), by −.5; seeds 0-19, x-1, 2026-12-18, k-th"
    )


def test_words_versions_and_plain_numbers_are_left_alone():
    text = "RK4 at 0.05 s, seed 1e, version 1.2e3x and item 3e-2b"
    assert reader_view.readable_numbers(text) == text


def test_prose_is_rewritten_but_code_output_and_mathematics_are_not():
    paragraph = nodes.paragraph("", "", nodes.Text("an error of 3.0e-05 m"))
    code = nodes.literal_block("x = 3.0e-05", "x = 3.0e-05")
    inline = nodes.literal("1e-9", "1e-9")
    math = nodes.math("10^{-9}", "1e-9")
    document = page(paragraph, code, nodes.paragraph("", "", inline, math))
    reader_view.clean_page(None, document, "test")
    assert paragraph.astext() == "an error of 3 × 10⁻⁵ m"
    assert code.astext() == "x = 3.0e-05"
    assert inline.astext() == "1e-9" and math.astext() == "1e-9"


def test_the_checked_output_marker_is_dropped_from_a_cells_displayed_source():
    source = "# NBVAL_CHECK_OUTPUT\nprint(rank)"
    block = nodes.literal_block(source, source)
    reader_view.clean_page(None, page(block), "test")
    assert block.astext() == "print(rank)" and block.rawsource == "print(rank)"


def test_a_cell_that_only_mentions_the_marker_later_is_left_alone():
    source = 'print("# NBVAL_CHECK_OUTPUT")'
    block = nodes.literal_block(source, source)
    reader_view.clean_page(None, page(block), "test")
    assert block.astext() == source


def test_a_text_node_that_has_lost_its_parent_is_left_alone():
    paragraph = nodes.paragraph("", "", nodes.Text("2.0e-03 m"))
    paragraph.children[0].parent = None  # as another transform may leave a node
    reader_view.clean_page(None, page(paragraph), "test")
    assert paragraph.astext() == "2.0e-03 m"
