"""The book's figures, in one style, every axis labelled with its unit.

Call :func:`use_book_style` once at the top of a chapter; then build figures with
:func:`new_figure` and the drawing functions below, which take an axes and return it, so
that a chapter can combine them freely.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import ArrayLike

from agv.params import VehicleParams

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
    "d_a": r"$d_a$ [m]",
}

_STYLE = {
    "figure.figsize": (BOOK_WIDTH, 3.6),
    "figure.dpi": 110,
    "figure.constrained_layout.use": True,
    "savefig.dpi": 110,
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
    """Apply the book's matplotlib style and make inline figures PNG only."""
    mpl.rcParams.update(_STYLE)
    try:
        from matplotlib_inline.backend_inline import set_matplotlib_formats
    except ImportError:  # outside Jupyter there is no inline backend to configure
        return
    set_matplotlib_formats("png")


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


def glue_figure(name: str, figure: Figure) -> None:
    """Glue a figure for a ``{glue:figure}`` directive, and close it.

    Closing keeps the inline backend from showing the figure a second time, as the
    cell's own output.
    """
    from myst_nb import glue

    glue(name, figure, display=False)
    plt.close(figure)


def vehicle_outline(params: VehicleParams, state: ArrayLike) -> dict[str, np.ndarray]:
    """Corners of the chassis and of the rear wheel at one pose, in the fixed frame.

    Parameters
    ----------
    params : VehicleParams
        The vehicle's geometry.
    state : array_like
        A state (at least ``x, y, theta, psi``).

    Returns
    -------
    dict
        ``"chassis"`` (4, 2), ``"rear_wheel"`` (4, 2), ``"front_axle"`` (2, 2) and
        ``"front_wheels"`` (2, 4, 2), in metres.
    """
    x, y, theta, psi = np.asarray(state, dtype=float)[:4]

    def to_world(points: np.ndarray, angle: float, origin: np.ndarray) -> np.ndarray:
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        return origin + points @ rotation.T

    def rectangle(length: float, width: float) -> np.ndarray:
        return np.array(
            [[length / 2, width / 2], [-length / 2, width / 2], [-length / 2, -width / 2],
             [length / 2, -width / 2]]
        )  # fmt: skip

    origin = np.array([x, y])
    half_width = params.d
    rear = params.Lv - params.f
    chassis = np.array(
        [[params.f, half_width], [-rear, half_width], [-rear, -half_width], [params.f, -half_width]]
    )
    hub = to_world(np.array([[-params.L, 0.0]]), theta, origin)[0]
    front_hubs = to_world(np.array([[0.0, params.d], [0.0, -params.d]]), theta, origin)
    return {
        "chassis": to_world(chassis, theta, origin),
        "rear_wheel": to_world(rectangle(2 * params.rp, params.sp), theta + psi, hub),
        "front_axle": front_hubs,
        "front_wheels": np.stack(
            [to_world(rectangle(2 * params.ra, params.sa), theta, hub_) for hub_ in front_hubs]
        ),
    }


def draw_vehicle(
    ax: Axes,
    params: VehicleParams,
    state: ArrayLike,
    *,
    color: str = COLORS["vehicle"],
    heading_length: float = 0.6,
) -> Axes:
    """Draw the chassis outline, the wheels and a heading arrow at one pose."""
    parts = vehicle_outline(params, state)
    ax.add_patch(Polygon(parts["chassis"], closed=True, fill=False, ec=color, lw=0.9))
    ax.add_patch(Polygon(parts["rear_wheel"], closed=True, fc=color, ec=color, lw=0.6))
    for wheel in parts["front_wheels"]:
        ax.add_patch(Polygon(wheel, closed=True, fc="white", ec=color, lw=0.6))
    axle = parts["front_axle"]
    ax.plot(axle[:, 0], axle[:, 1], color=color, lw=0.8)
    x, y, theta = np.asarray(state, dtype=float)[:3]
    ax.annotate(
        "",
        xy=(x + heading_length * np.cos(theta), y + heading_length * np.sin(theta)),
        xytext=(x, y),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 1.0},
    )
    return ax


def plot_path(
    ax: Axes,
    states: ArrayLike,
    *,
    params: VehicleParams | None = None,
    poses: Sequence[int] = (),
    label: str | None = None,
    color: str = COLORS["truth"],
    linestyle: str = "-",
) -> Axes:
    """The path of the front axle midpoint in the plane, with the vehicle at some poses.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    states : array_like, shape (k, 6)
        States along the path.
    params : VehicleParams, optional
        Needed only to draw the vehicle at ``poses``.
    poses : sequence of int
        Indices into ``states`` where the vehicle outline and heading are drawn.
    label, color, linestyle
        For the path's line.
    """
    states = np.asarray(states, dtype=float)
    ax.plot(states[:, 0], states[:, 1], color=color, ls=linestyle, label=label)
    if poses and params is None:
        raise ValueError("params is needed to draw the vehicle at the poses")
    for index in poses:
        draw_vehicle(ax, params, states[index], color=color)
    ax.set_xlabel(r"$x$ [m]")
    ax.set_ylabel(r"$y$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    return ax


def plot_states(
    axes: np.ndarray,
    t: ArrayLike,
    states: ArrayLike,
    *,
    label: str | None = None,
    color: str = COLORS["truth"],
    linestyle: str = "-",
) -> np.ndarray:
    """The six states against time on six axes (any array of six), labelled with units."""
    flat = np.asarray(axes).ravel()
    if flat.size != 6:
        raise ValueError(f"axes must hold six axes, got {flat.size}")
    states = np.asarray(states, dtype=float)
    for index, ax in enumerate(flat):
        ax.plot(t, states[:, index], color=color, ls=linestyle, label=label)
        ax.set_ylabel(STATE_LABELS[index])
    for ax in np.asarray(axes)[-1].ravel():
        ax.set_xlabel("time [s]")
    return axes
