"""The book's figure style: sizes, colours, axis labels, and figure creation and gluing."""

from __future__ import annotations

import io
from collections.abc import Sequence

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = [
    "BOOK_WIDTH",
    "COLORS",
    "INPUT_LABELS",
    "SENSOR_LABELS",
    "STATE_LABELS",
    "VARIANT_LABELS",
    "figure_png",
    "glue_figure",
    "legend_above",
    "new_figure",
    "use_book_style",
]

#: Width of a figure at the book's text width, inches.
BOOK_WIDTH = 7.0

#: One colour per role, the same in every chapter.
COLORS = {
    "truth": "0.15",
    "derived": "C0",
    "report": "C3",
    "nominal": "C1",
    "target": "C2",
    "measurement": "C4",
    "vehicle": "0.35",
    "ekf": "C0",
    "iekf": "C9",
    "rts": "C2",
    "ukf": "C3",
    "urts": "C1",
    "bound": "0.45",
}

#: Axis labels of the six states, with units.
STATE_LABELS = (
    r"$x$ [m]",
    r"$y$ [m]",
    r"$\theta$ [rad]",
    r"$\psi$ [rad]",
    r"$\dot\psi$ [rad/s]",
    r"$\dot\varphi$ [rad/s]",
)
#: Axis labels of the two inputs, with units.
INPUT_LABELS = (r"$\tau_\varphi$ [N m]", r"$\tau_\psi$ [N m]")
#: Axis labels of the four sensors, with units.
SENSOR_LABELS = {
    "phi_dot": r"$\dot\varphi$ [rad/s]",
    "psi": r"$\psi$ [rad]",
    "x": r"$x$ [m]",
    "d_a": r"$\rho$ [m]",
}
#: Legend labels of the two sets of equations of motion.
VARIANT_LABELS = {"derived": "derived equations", "report": "report's printed equations"}
#: Resolution of the figures, dots per inch: a figure at the book's width is 1400 pixels
#: wide, about twice the width it is shown at, so that it stays sharp on high-density
#: screens.
DPI = 200

_STYLE = {
    "figure.figsize": (BOOK_WIDTH, 3.6),
    "figure.dpi": DPI,
    "figure.constrained_layout.use": True,
    "savefig.dpi": DPI,
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "legend.framealpha": 0.9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.4,
    "image.cmap": "viridis",
}


def use_book_style() -> None:
    """Apply the book's matplotlib style and make inline figures PNG only.

    In IPython, figures are then shown (and glued) as :func:`figure_png` draws them.
    """
    mpl.rcParams.update(_STYLE)
    try:
        from IPython import get_ipython
        from matplotlib_inline.backend_inline import set_matplotlib_formats
    except ImportError:  # outside Jupyter there is no inline backend to configure
        return
    set_matplotlib_formats("png")
    shell = get_ipython()
    if shell is not None:
        shell.display_formatter.formatters["image/png"].for_type(Figure, figure_png)


def figure_png(figure: Figure) -> bytes:
    """The figure as a PNG at :data:`DPI`, cropped to its content, in 256 colours.

    A palette of 256 colours keeps the antialiased lines and text of these figures
    unchanged to the eye and makes the file three to four times smaller than a full
    colour one, so that the high resolution costs little to download.
    """
    from PIL import Image

    full = io.BytesIO()
    figure.savefig(full, format="png", dpi=DPI, bbox_inches="tight", facecolor="white")
    full.seek(0)
    with Image.open(full) as image:
        palette = image.convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE)
    small = io.BytesIO()
    palette.save(small, format="PNG", optimize=True)
    return small.getvalue()


def new_figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    height: float = 3.6,
    sharex: bool | str = False,
    sharey: bool | str = False,
) -> tuple[Figure, np.ndarray]:
    """A figure at the book's width with a grid of axes (always returned as an array)."""
    figure, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(BOOK_WIDTH, height),
        sharex=sharex,
        sharey=sharey,
        squeeze=False,
    )
    return figure, axes


def legend_above(figure: Figure, axes: Sequence[Axes], *, markerscale: float = 1.0) -> None:
    """One legend above the panels, off the data, with every distinct entry of ``axes``.

    The "outside" placement needs the constrained layout, which the book's style sets;
    it is set here too, so that the legend never lands on the data.
    """
    figure.set_layout_engine("constrained")
    entries: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    figure.legend(
        list(entries.values()), list(entries), loc="outside upper center",
        ncols=min(4, len(entries)), frameon=False, markerscale=markerscale,
    )  # fmt: skip


def glue_figure(name: str, figure: Figure) -> None:
    """Glue a figure for a ``{glue:figure}`` directive, and close it.

    Closing keeps the inline backend from showing the figure a second time, as the
    cell's own output.
    """
    from myst_nb import glue

    glue(name, figure, display=False)
    plt.close(figure)
