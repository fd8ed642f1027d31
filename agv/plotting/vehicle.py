"""The model chapters' figures: the vehicle drawn to scale, paths, states, inputs, samples."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Polygon
from numpy.typing import ArrayLike

from agv.params import VehicleParams
from agv.plotting.style import COLORS, INPUT_LABELS, STATE_LABELS

if TYPE_CHECKING:
    from agv.experiments import SteeringSweep

__all__ = [
    "draw_vehicle",
    "draw_vehicle_diagram",
    "mark_instants",
    "plot_inputs",
    "plot_path",
    "plot_samples",
    "plot_states",
    "plot_steering_sweep",
    "plot_validation_path",
    "vehicle_outline",
]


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


def draw_vehicle_diagram(ax: Axes, params: VehicleParams, state: ArrayLike) -> Axes:
    """The vehicle at one pose with its coordinates and dimensions marked.

    Marks the front axle midpoint ``(x, y)``, the heading ``theta``, the steering angle
    ``psi`` of the rear wheel, the centre of mass ``G`` a distance ``l`` behind the front
    axle, the wheelbase ``L`` and the half track ``d``.
    """
    state = np.asarray(state, dtype=float)
    x, y, theta, psi = state[:4]
    along = np.array([np.cos(theta), np.sin(theta)])
    left = np.array([-np.sin(theta), np.cos(theta)])
    origin = np.array([x, y])
    hub = origin - params.L * along
    centre = origin - params.l * along
    draw_vehicle(ax, params, state, heading_length=0.0)
    muted = COLORS["vehicle"]
    # Body axis through the rear hub and ahead of the front axle, with the heading arrow.
    axis = np.stack([hub - 0.3 * along, origin + 1.2 * along])
    ax.plot(axis[:, 0], axis[:, 1], color=muted, ls=":", lw=0.8)
    ax.annotate("", xy=origin + 1.1 * along, xytext=origin,
                arrowprops={"arrowstyle": "->", "color": COLORS["derived"], "lw": 1.5})  # fmt: skip
    ax.plot([x, x + 1.2], [y, y], color=muted, ls="--", lw=0.8)
    arc = np.linspace(0.0, theta, 30)
    ax.plot(x + 0.8 * np.cos(arc), y + 0.8 * np.sin(arc), color=COLORS["derived"], lw=1.0)
    ax.text(x + 0.9 * np.cos(theta / 2), y + 0.9 * np.sin(theta / 2), r"$\theta$",
            color=COLORS["derived"])  # fmt: skip
    # Steering: the rear wheel's direction against the body axis.
    wheel = np.array([np.cos(theta + psi), np.sin(theta + psi)])
    ax.annotate("", xy=hub + 0.7 * wheel, xytext=hub,
                arrowprops={"arrowstyle": "->", "color": COLORS["report"], "lw": 1.5})  # fmt: skip
    arc = theta + np.linspace(0.0, psi, 30)
    ax.plot(hub[0] + 0.5 * np.cos(arc), hub[1] + 0.5 * np.sin(arc), color=COLORS["report"])
    label = hub + 0.8 * np.array([np.cos(theta + psi / 2), np.sin(theta + psi / 2)])
    ax.text(*label, r"$\psi$", color=COLORS["report"], ha="center", va="center")
    # Points and dimensions; dimension lines run outside the chassis, on its right.
    for point, name, place in ((origin, r"$(x, y)$", -0.2 * left), (centre, r"$G$", -0.15 * left)):
        ax.plot(*point, "o", color=COLORS["truth"], ms=4)
        ax.text(*(point + place), name, color=COLORS["truth"], ha="center", va="center")
    ax.plot(*hub, "o", color=COLORS["report"], ms=4)
    for start, end, name, shift in (
        (origin, hub, r"$L$", -(params.d + 0.4)),
        (origin, centre, r"$l$", -(params.d + 0.2)),
        (origin, origin + params.d * left, r"$d$", 0.0),
    ):
        a, b = start + shift * left, end + shift * left
        ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "<->", "color": muted, "lw": 0.8})
        place = (a + b) / 2 + (0.12 * along if shift == 0 else -0.1 * left)
        ax.text(*place, name, color=muted, ha="center", va="center")
        ax.update_datalim([a, b, place])
    ax.autoscale_view()
    ax.set_xlabel(r"$x$ [m]")
    ax.set_ylabel(r"$y$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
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


# --- 03-case-study figures ---


def plot_inputs(
    axes: np.ndarray,
    edges: ArrayLike,
    inputs: ArrayLike,
    *,
    components: Sequence[int] = (0, 1),
    label: str | None = None,
    color: str = COLORS["nominal"],
    linestyle: str = "-",
    linewidth: float | None = None,
) -> np.ndarray:
    """Torques held from one edge to the next, one component per axes.

    Parameters
    ----------
    axes : array of Axes
        One per entry of ``components``.
    edges : array_like, shape (n + 1,)
        Times where the held values change, s: ``inputs[i]`` holds on
        ``[edges[i], edges[i + 1])``.
    inputs : array_like, shape (n, 2)
        The torques ``(tau_phi, tau_psi)``, N m.
    components : sequence of int
        Which torque each axes shows: 0 for ``tau_phi``, 1 for ``tau_psi``.
    label, color, linestyle, linewidth
        For the lines.
    """
    flat = np.asarray(axes).ravel()
    if flat.size != len(components):
        raise ValueError(f"axes must hold {len(components)} axes, got {flat.size}")
    inputs = np.asarray(inputs, dtype=float)
    for index, ax in zip(components, flat, strict=True):
        ax.stairs(
            inputs[:, index],
            edges,
            baseline=None,
            color=color,
            ls=linestyle,
            lw=linewidth,
            label=label,
        )
        ax.set_ylabel(INPUT_LABELS[index])
        ax.set_xlabel("time [s]")
    return axes


def plot_samples(
    ax: Axes,
    times: ArrayLike,
    values: ArrayLike,
    *,
    label: str | None = None,
    color: str = COLORS["measurement"],
    size: float = 2.5,
) -> Axes:
    """Sensor samples as dots, against time."""
    ax.plot(times, values, ls="none", marker="o", ms=size, mew=0, color=color, label=label)
    ax.set_xlabel("time [s]")
    return ax


def plot_steering_sweep(
    axes: np.ndarray,
    sweep: SteeringSweep,
    *,
    cmap: str = "coolwarm",
) -> np.ndarray:
    """Paths and end points of runs with a scaled steering input, and how far they end.

    Left: the path of every run coloured by its change of the steering input (with a colour
    bar), the reference path in the truth's colour, each end point a dot. Right: the
    distance of each end point from the reference's against the change.

    Parameters
    ----------
    axes : array of two Axes
        The plane and the distance plot.
    sweep : SteeringSweep
        The runs, from :func:`agv.experiments.steering_sweep`.
    cmap : str
        Colour map of the change.
    """
    plane, distance_ax = np.asarray(axes).ravel()
    percent = sweep.percent
    limit = float(np.max(np.abs(percent))) or 1.0
    mappable = mpl.cm.ScalarMappable(mpl.colors.Normalize(-limit, limit), cmap)
    for change, path in zip(percent, sweep.states, strict=True):
        color = mappable.to_rgba(change)
        plane.plot(path[:, 0], path[:, 1], color=color, lw=0.7)
        plane.plot(*path[-1, :2], ls="none", marker="o", ms=3.5, color=color)
    plot_path(plane, sweep.reference_states, label="nominal input", color=COLORS["truth"])
    plane.plot(*sweep.reference, ls="none", marker="o", ms=5, color=COLORS["truth"])
    plane.figure.colorbar(mappable, ax=plane, label="change of the steering input [%]")
    order = np.argsort(percent)
    distance_ax.plot(
        percent[order], sweep.distance[order], color=COLORS["derived"], marker="o", ms=3
    )
    distance_ax.set_xlabel("change of the steering input [%]")
    distance_ax.set_ylabel("end point moved by [m]")
    return axes


# --- 02-validation figures ---


def mark_instants(
    ax: Axes,
    t: ArrayLike,
    states: ArrayLike,
    instants: Sequence[float],
    *,
    params: VehicleParams,
    color: str = COLORS["vehicle"],
    heading_length: float = 0.6,
    label_offset: tuple[float, float] = (5.0, 5.0),
    travel_color: str | None = None,
) -> Axes:
    """The vehicle outline, its heading and the time, at some instants along a path.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    t : array_like, shape (k,)
        Times of the states, s.
    states : array_like, shape (k, 6)
        States along the path.
    instants : sequence of float
        Times to mark, s; each is drawn at the sample nearest to it and labelled with
        that sample's time.
    params : VehicleParams
        The vehicle's geometry (the outline is drawn to scale).
    color : str
        Colour of the outline, the arrow and the label.
    heading_length : float
        Length of the heading arrow, m: a few percent of the plotted extent keeps it
        visible when the vehicle itself is small on the plot.
    label_offset : tuple of float
        Offset of each time label from the front axle midpoint, points.
    travel_color : str, optional
        If given, a second arrow in this colour shows the direction of travel: along the
        heading or against it, by the sign of the speed ``rp phi_dot cos(psi)``.
    """
    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float)
    for instant in instants:
        index = int(np.argmin(np.abs(t - instant)))
        x, y, theta, psi, _, phi_dot = states[index]
        draw_vehicle(ax, params, states[index], color=color, heading_length=heading_length)
        direction = np.sign(params.rp * phi_dot * np.cos(psi))
        if travel_color is not None and direction != 0:
            tip = (x + direction * heading_length * np.cos(theta),
                   y + direction * heading_length * np.sin(theta))  # fmt: skip
            arrow = {"arrowstyle": "-|>", "color": travel_color, "lw": 1.2}
            ax.annotate("", xy=tip, xytext=(x, y), arrowprops=arrow)
        ax.annotate(
            f"{t[index]:g} s",
            xy=states[index, :2],
            xytext=label_offset,
            textcoords="offset points",
            fontsize=8,
            color=color,
        )
    return ax


def plot_validation_path(
    ax: Axes,
    t: ArrayLike,
    paths: dict[str, ArrayLike],
    *,
    params: VehicleParams,
    instants: Sequence[float],
    heading_length: float,
    zoom_ax: Axes | None = None,
    zoom_limits: tuple[tuple[float, float], tuple[float, float]] | None = None,
    zoom_instants: Sequence[float] = (),
) -> Axes:
    """The paths of one case under each set of equations, with the vehicle at some instants.

    Parameters
    ----------
    ax : Axes
        Where to draw the whole paths.
    t : array_like, shape (k,)
        Times of the states, s (the same grid for every path).
    paths : dict
        States (k, 6) by variant, ``"derived"`` and/or ``"report"``; the derived path is
        drawn solid with the vehicle at ``instants``, the report's dashed.
    params : VehicleParams
        The vehicle's geometry.
    instants : sequence of float
        Times at which the vehicle is drawn on the derived path, s.
    heading_length : float
        Length of the heading arrows on ``ax``, m.
    zoom_ax : Axes, optional
        A second axes where the region ``zoom_limits`` is drawn enlarged, with the vehicle
        at ``zoom_instants``; the region is outlined on ``ax``.
    zoom_limits : ((x0, x1), (y0, y1)), optional
        The enlarged region, m; required with ``zoom_ax``.
    zoom_instants : sequence of float
        Times at which the vehicle is drawn in the enlarged region, s, with an arrow for
        the direction of travel beside the heading arrow.
    """
    labels = {"derived": "derived equations", "report": "report's printed equations"}
    styles = {"derived": "-", "report": "--"}
    targets = [ax] if zoom_ax is None else [ax, zoom_ax]
    for target in targets:
        for variant, states in paths.items():
            plot_path(
                target,
                states,
                label=labels[variant],
                color=COLORS[variant],
                linestyle=styles[variant],
            )
    derived = paths["derived"]
    mark_instants(ax, t, derived, instants, params=params, heading_length=heading_length)
    ax.legend(loc="best")
    if zoom_ax is not None:
        if zoom_limits is None:
            raise ValueError("zoom_limits is needed with zoom_ax")
        (x0, x1), (y0, y1) = zoom_limits
        mark_instants(
            zoom_ax, t, derived, zoom_instants, params=params, travel_color=COLORS["derived"]
        )
        zoom_ax.set_xlim(x0, x1)
        zoom_ax.set_ylim(y0, y1)
        zoom_ax.set_aspect("equal", adjustable="box")
        ax.indicate_inset((x0, y0, x1 - x0, y1 - y0), edgecolor="0.5")
    return ax
