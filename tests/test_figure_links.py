"""The book's figure extension: alt text from the caption, and a link to the full size."""

import sys
from pathlib import Path
from types import SimpleNamespace

from docutils import nodes
from docutils.frontend import get_default_settings
from docutils.parsers.rst import Parser
from docutils.utils import new_document

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import figure_links


def figure_document(alt=None):
    document = new_document("test", get_default_settings(Parser))
    image = nodes.image(uri="abc123.png")
    if alt is not None:
        image["alt"] = alt
    caption = nodes.caption("", "The errors of the EKF over 30 s. The band is 3 sigma.")
    document += nodes.figure("", image, caption)
    return document, image


def app(required=False):
    return SimpleNamespace(config=SimpleNamespace(figure_alt_required=required))


def test_a_figure_without_alt_text_gets_its_captions_first_sentence():
    document, image = figure_document()
    figure_links.describe_figures(app(), document)
    assert image["alt"] == "The errors of the EKF over 30 s."


def test_an_explicit_alt_text_is_kept():
    document, image = figure_document(alt="Six panels of errors against time.")
    figure_links.describe_figures(app(), document)
    assert image["alt"] == "Six panels of errors against time."


def test_every_figure_is_set_to_the_column_width_so_that_it_links_to_its_full_size():
    document, image = figure_document()
    figure_links.describe_figures(app(), document)
    assert image["width"] == "100%"


def test_a_missing_alt_is_reported_when_required(monkeypatch):
    warnings = []
    monkeypatch.setattr(figure_links.logger, "warning", lambda *a, **k: warnings.append(a))
    document, _ = figure_document()
    figure_links.describe_figures(app(required=True), document)
    assert warnings and "alt" in warnings[0][0]


def test_first_sentence_stops_at_a_full_stop_before_a_capital_only():
    assert figure_links.first_sentence("At 0.58 s the pulse starts. Then") == (
        "At 0.58 s the pulse starts."
    )
    assert figure_links.first_sentence("e.g. this\n  one") == "e.g. this one"
