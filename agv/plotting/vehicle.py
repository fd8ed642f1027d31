"""The model chapters' figures: the vehicle drawn to scale, paths, states, inputs, samples."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon
from numpy.typing import ArrayLike

from agv.params import VehicleParams
from agv.plotting.style import (
    COLORS,
    INPUT_LABELS,
    SENSOR_LABELS,
    STATE_LABELS,
    VARIANT_LABELS,
    new_figure,
)

if TYPE_CHECKING:
    from collections.abc import Mapping

    from agv.motion import EnergyBalance, LocalErrors
    from agv.simulation import Run
    from agv.variations import SteeringSweep

__all__ = [
    "case_inputs_figure",
    "case_path_figure",
    "draw_vehicle",
    "draw_vehicle_diagram",
    "energy_balance_figure",
    "local_errors_figure",
    "mark_instants",
    "mechanism_figure",
    "plot_inputs",
    "plot_path",
    "plot_samples",
    "plot_states",
    "plot_steering_sweep",
    "plot_validation_path",
    "reversal_figure",
    "sensors_figure",
    "sweep_figure",
    "variant_states_figure",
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
    """The vehicle at one pose with its points, coordinates and dimensions marked.

    Marks the points O (the front axle midpoint, at ``(x, y)``), G (the chassis's centre
    of mass, ``l_G`` behind O), P (the rear wheel's hub, a wheelbase ``L`` behind O) and
    F1, F2 (the left and right front hubs, ``d`` to each side), upright as points are;
    the heading ``theta``; the steering angle ``psi`` of the rear wheel. The dimensions
    ``L`` and ``l_G`` run on the vehicle's right, with extension lines from their points.
    """
    state = np.asarray(state, dtype=float)
    x, y, theta, psi = state[:4]
    along = np.array([np.cos(theta), np.sin(theta)])
    left = np.array([-np.sin(theta), np.cos(theta)])
    origin = np.array([x, y])
    points = {
        "O": origin,
        "G": origin - params.lG * along,
        "P": origin - params.L * along,
        "F_1": origin + params.d * left,
        "F_2": origin - params.d * left,
    }
    draw_vehicle(ax, params, state, heading_length=0.0)
    muted = COLORS["vehicle"]
    hub = points["P"]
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
    # The points, upright, each labelled beside it.
    places = {"O": 0.2 * along + 0.12 * left, "G": 0.14 * along - 0.1 * left, "P": -0.18 * left,
              "F_1": 0.15 * along, "F_2": 0.15 * along}  # fmt: skip
    for name, point in points.items():
        ax.plot(*point, "o", color=COLORS["report"] if name == "P" else COLORS["truth"], ms=4)
        ax.text(*(point + places[name]), rf"$\mathrm{{{name}}}$", color=COLORS["truth"],
                ha="center", va="center")  # fmt: skip
    ax.text(*(origin + 0.3 * along - 0.22 * left), r"$(x, y)$", color=COLORS["truth"],
            ha="center", va="center", fontsize=8)  # fmt: skip
    # Dimensions: L and l_G on the right, with extension lines; d across the front axle.
    for start, end, name, shift in (
        (origin, hub, r"$L$", -(params.d + 0.45)),
        (origin, points["G"], r"$l_G$", -(params.d + 0.2)),
    ):
        for point in (start, end):
            extension = np.stack([point - 0.08 * left, point + (shift - 0.06) * left])
            ax.plot(extension[:, 0], extension[:, 1], color=muted, lw=0.5)
        a, b = start + shift * left, end + shift * left
        _dimension(ax, a, b, name, (a + b) / 2 - 0.12 * left)
    _dimension(ax, origin, points["F_1"], r"$d$", origin + 0.5 * params.d * left - 0.15 * along)
    ax.autoscale_view()
    ax.set_xlabel(r"$x$ [m]")
    ax.set_ylabel(r"$y$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    return ax


def _dimension(ax: Axes, a: np.ndarray, b: np.ndarray, name: str, place: np.ndarray) -> None:
    """A dimension arrow from ``a`` to ``b`` with its name at ``place``."""
    muted = COLORS["vehicle"]
    ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "<->", "color": muted, "lw": 0.8})
    ax.text(*place, name, color=muted, ha="center", va="center")
    ax.update_datalim([a, b, place])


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
        The runs, from :func:`agv.variations.steering_sweep`.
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
    label_side: int | None = None,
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
    label_side : {1, -1}, optional
        Each time label is put outside the chassis, beside the middle of its left side
        (1) or its right side (-1), a few points further out, so that it never sits on
        the outline. By default, the side farther from the path.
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
        sides = (1, -1) if label_side is None else (label_side,)
        anchors = {side: _side_anchor(params, states[index], side) for side in sides}
        side = max(sides, key=lambda s: np.min(np.linalg.norm(states[:, :2] - anchors[s], axis=1)))
        _label_beside(ax, states[index], anchors[side], f"{t[index]:g} s", side, color)
    return ax


def _side_anchor(params: VehicleParams, state: ArrayLike, side: int) -> np.ndarray:
    """The middle of the chassis outline's left (1) or right (-1) side, m."""
    x, y, theta = np.asarray(state, dtype=float)[:3]
    along = np.array([np.cos(theta), np.sin(theta)])
    outward = side * np.array([-np.sin(theta), np.cos(theta)])
    return np.array([x, y]) + (params.f - params.Lv / 2) * along + params.d * outward


def _label_beside(
    ax: Axes, state: ArrayLike, anchor: np.ndarray, text: str, side: int, color: str
) -> None:
    """Write ``text`` a few points outside ``anchor``, away from the chassis."""
    theta = float(np.asarray(state, dtype=float)[2])
    outward = side * np.array([-np.sin(theta), np.cos(theta)])
    ha = "left" if outward[0] > 0.4 else "right" if outward[0] < -0.4 else "center"
    va = "bottom" if outward[1] > 0.4 else "top" if outward[1] < -0.4 else "center"
    ax.annotate(
        text,
        xy=anchor,
        xytext=4 * outward,
        textcoords="offset points",
        ha=ha,
        va=va,
        fontsize=8,
        color=color,
    )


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
    styles = {"derived": "-", "report": "--"}
    targets = [ax] if zoom_ax is None else [ax, zoom_ax]
    for target in targets:
        for variant, states in paths.items():
            plot_path(
                target,
                states,
                label=VARIANT_LABELS[variant],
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


# --- Whole figures, one call each from a chapter ---


def energy_balance_figure(
    balances: Mapping[str, EnergyBalance], *, marker_every: float = 1.0
) -> Figure:
    """Kinetic energy gained against the work of the torques, and their mismatch.

    Top: the energy gained (line) and the work (open markers, every ``marker_every``
    seconds, so that both show where they coincide), one colour per set of equations.
    Bottom: ``|T(t) - T(0) - E_tau(t)| / max T`` on a log scale.

    Parameters
    ----------
    balances : mapping
        :class:`agv.motion.EnergyBalance` by variant, ``"derived"`` and/or ``"report"``.
    marker_every : float
        Spacing of the work's markers, s.
    """
    fig, axes = new_figure(2, 1, height=5.0, sharex=True)
    top, bottom = axes[:, 0]
    for variant, balance in balances.items():
        color, name = COLORS[variant], VARIANT_LABELS[variant]
        step = max(1, round(marker_every / (balance.t[1] - balance.t[0])))
        top.plot(balance.t, balance.gained / 1e3, color=color, label=f"energy gained, {name}")
        top.plot(balance.t[::step], balance.work[::step] / 1e3, ls="none", marker="o", ms=3.5,
                 mfc="none", color=color, label=f"work of the torques, {name}")  # fmt: skip
        relative = balance.mismatch / np.abs(balance.gained).max()
        bottom.semilogy(balance.t[1:], np.maximum(relative[1:], 1e-17), color=color, label=name)
    top.set_ylabel("energy [kJ]")
    top.legend(loc="upper left", fontsize=8)
    bottom.set_ylabel(r"$|\Delta T - E_\tau| / \max T$ [-]")
    bottom.set_xlabel("time [s]")
    bottom.legend(loc="center right", fontsize=8)
    return fig


def variant_states_figure(
    t: ArrayLike, paths: Mapping[str, ArrayLike], *, marker: float | None = None
) -> Figure:
    """The six states of one case under each set of equations, a time marked if given.

    Parameters
    ----------
    t : array_like, shape (k,)
        Times, s.
    paths : mapping
        States (k, 6) by variant: the derived ones solid, the report's dashed.
    marker : float, optional
        A time to mark with a dotted line on every panel (a reversal), s.
    """
    fig, axes = new_figure(3, 2, height=5.6, sharex=True)
    for variant, states in paths.items():
        plot_states(axes, t, states, label=VARIANT_LABELS[variant], color=COLORS[variant],
                    linestyle="-" if variant == "derived" else "--")  # fmt: skip
    if marker is not None:
        for ax in axes.ravel():
            ax.axvline(marker, color=COLORS["vehicle"], ls=":", lw=1.0)
    axes[0, 0].legend(loc="best", fontsize=8)
    return fig


def mechanism_figure(cases: Mapping[str, Run], *, reversal: float) -> Figure:
    """Signed speed, steering angle and yaw rates of some cases, against time.

    Top: the signed speed ``rp phi_dot cos(psi)``; middle: ``psi``, with ``pi/2`` and ``pi``
    marked; bottom: each case's chassis yaw rate ``theta_dot`` (solid) and the rear wheel's
    yaw rate in space ``omega = theta_dot + psi_dot`` of the first case (dashed). A dotted
    line marks ``reversal`` on every panel.

    Parameters
    ----------
    cases : mapping
        Runs by legend label (at most two: blue, then orange).
    reversal : float
        The time to mark, s.
    """
    from agv.motion import chassis_yaw_rate, wheel_yaw_rate

    if not 1 <= len(cases) <= 2:
        raise ValueError(f"cases must hold one or two runs, got {len(cases)}")
    colors = (COLORS["derived"], COLORS["nominal"])[: len(cases)]
    fig, axes = new_figure(3, 1, height=6.4, sharex=True)
    speed_ax, steer_ax, rate_ax = axes[:, 0]
    for (label, run), color in zip(cases.items(), colors, strict=True):
        speed_ax.plot(run.t, run.speed, color=color, label=label)
        steer_ax.plot(run.t, run.x[:, 3], color=color, label=label)
        rate_ax.plot(run.t, chassis_yaw_rate(run), color=color, label=rf"$\dot\theta$, {label}")
    first = next(iter(cases.values()))
    rate_ax.plot(first.t, wheel_yaw_rate(first), color=COLORS["truth"], ls="--",
                 label=r"$\omega = \dot\theta + \dot\psi$")  # fmt: skip
    for ax in axes[:, 0]:
        ax.axvline(reversal, color=COLORS["vehicle"], ls=":", lw=1.0)
    speed_ax.axhline(0.0, color=COLORS["vehicle"], lw=0.8)
    for level in (np.pi / 2, np.pi):
        steer_ax.axhline(level, color=COLORS["vehicle"], ls="--", lw=0.8)
    steer_ax.set_yticks([0, np.pi / 2, np.pi], ["0", r"$\pi/2$", r"$\pi$"])
    speed_ax.set_ylabel(r"signed speed $v_\parallel$ [m/s]")
    steer_ax.set_ylabel(r"$\psi$ [rad]")
    rate_ax.set_ylabel("yaw rate [rad/s]")
    rate_ax.set_xlabel("time [s]")
    speed_ax.legend(loc="lower left", fontsize=8)
    rate_ax.legend(loc="upper right", fontsize=8)
    return fig


def case_inputs_figure(run: Run, *, window: float = 0.15) -> Figure:
    """The torques of a run: nominal, applied (the truth's) and held on the filter grid.

    Top: the drive and steering torques over the whole run. Bottom: the steering torque
    near the profile's first two edges after ``t = 0``, ``window`` seconds either side,
    with the filter grid as faint vertical lines.

    Raises
    ------
    ValueError
        If the nominal profile has fewer than two edges after ``t = 0``.
    """
    scenario = run.scenario
    edges = scenario.inputs.edges(scenario.duration)[1:3]
    if edges.size < 2:
        raise ValueError("the nominal profile needs two edges after t = 0 to zoom on")
    nominal_edges = np.append(scenario.inputs.breakpoints, scenario.duration)
    felt_edges, felt = run.applied_pieces()
    fig, axes = new_figure(2, 2, height=5.2)
    panels = ((axes[0], (0, 1)), (axes[1], (1, 1)))
    for pair, components in panels:
        plot_inputs(pair, felt_edges, felt, components=components, label="applied (truth)",
                    color=COLORS["truth"], linewidth=0.8)  # fmt: skip
        plot_inputs(pair, nominal_edges, scenario.inputs.values, components=components,
                    label="nominal", linewidth=1.8)  # fmt: skip
        plot_inputs(pair, run.t, run.u_nominal, components=components,
                    label="nominal, held on the grid", color=COLORS["derived"],
                    linestyle="--")  # fmt: skip
    for ax in axes[0]:
        ax.set_xlim(0.0, scenario.duration)
    axes[0, 0].set_title("drive torque")
    axes[0, 1].set_title("steering torque")
    for ax, edge in zip(axes[1], edges, strict=True):
        ax.set_xlim(edge - window, edge + window)
        ax.set_xticks(run.t[(run.t >= edge - window) & (run.t <= edge + window)], minor=True)
        ax.grid(True, which="minor", axis="x", alpha=0.15)
        ax.set_title(f"steering torque near {edge:g} s")
    axes[1, 1].legend(loc="upper right", fontsize=8)
    return fig


def case_path_figure(
    runs: Mapping[str, Run],
    *,
    target: tuple[float, float],
    early: float,
    instants: tuple[Sequence[float], Sequence[float]],
) -> Figure:
    """The case's path under each set of equations: the whole run, and its first seconds.

    Parameters
    ----------
    runs : mapping
        Runs by variant, with ``"derived"`` (drawn with the vehicle at the instants).
    target : (float, float)
        A point to mark, the report's end point, m.
    early : float
        The right panel shows the paths up to this time, s.
    instants : (sequence, sequence)
        Times at which the vehicle is drawn on the left and on the right panel, s.
    """
    derived = runs["derived"]
    fig, axes = new_figure(1, 2, height=4.6)
    for ax, shown, times in zip(axes[0], (None, derived.t <= early), instants, strict=True):
        window = slice(None) if shown is None else shown
        for variant, run in runs.items():
            plot_path(ax, run.x[window], label=VARIANT_LABELS[variant], color=COLORS[variant],
                      linestyle="-" if variant == "derived" else "--")  # fmt: skip
        mark_instants(ax, derived.t, derived.x, times, params=derived.scenario.params,
                      color=COLORS["truth"])  # fmt: skip
        ax.plot(0, 0, "s", color=COLORS["truth"], ms=6, label="start")
    whole, first = axes[0]
    whole.plot(*derived.x[-1, :2], "o", color=COLORS["truth"], ms=6, label="end")
    whole.plot(*target, "*", color=COLORS["target"], ms=13, label="the report's end point")
    whole.set_title("the whole run")
    first.set_title(f"the first {early:g} s")
    fig.legend(*whole.get_legend_handles_labels(), loc="outside lower center", ncols=3,
               fontsize=8)  # fmt: skip
    return fig


def sensors_figure(run: Run, *, zoom: tuple[float, float]) -> Figure:
    """Each sensor's samples against its noise-free reading: the whole run, and a zoom.

    One row per sensor of the run's scenario: left the whole run, right the interval
    ``zoom`` (s), each with the noisy samples as dots and the exact readings at the same
    times (:attr:`agv.simulation.Run.true_measurements`) as a line.
    """
    sensors = run.scenario.sensors
    fig, axes = new_figure(len(sensors), 2, height=2.1 * len(sensors), sharex="col")
    for row, sensor in zip(axes, sensors, strict=True):
        times, values = run.measurements.of(sensor.name)
        _, exact = run.true_measurements.of(sensor.name)
        inside = (times >= zoom[0]) & (times <= zoom[1])
        for ax, shown, size in ((row[0], slice(None), 1.5), (row[1], inside, 3.5)):
            plot_samples(ax, times[shown], values[shown], label="samples", size=size)
            ax.plot(times[shown], exact[shown], color=COLORS["truth"], lw=0.9, label="truth")
            ax.set_ylabel(SENSOR_LABELS[sensor.name])
            ax.set_xlabel("")
        span = np.concatenate([values[inside], exact[inside]])
        margin = 0.1 * np.ptp(span)
        row[1].set_ylim(span.min() - margin, span.max() + margin)
        row[1].set_xlim(zoom)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].set_title("whole run")
    axes[0, 1].set_title(f"zoom, {zoom[0]:g} to {zoom[1]:g} s")
    axes[0, 1].legend(loc="lower right", fontsize=8)
    return fig


def reversal_figure(run: Run, *, reversal: float) -> Figure:
    """The signed speed and the steering angle of a run, with a reversal marked."""
    fig, axes = new_figure(1, 2, height=3.2, sharex=True)
    speed_ax, steer_ax = axes[0]
    speed_ax.plot(run.t, run.speed, color=COLORS["truth"], label=r"$v_\parallel$")
    speed_ax.axhline(0, color=COLORS["vehicle"], lw=0.8)
    speed_ax.set_ylabel(r"signed speed $v_\parallel$ [m/s]")
    steer_ax.plot(run.t, run.x[:, 3], color=COLORS["truth"], label=r"$\psi$")
    steer_ax.axhline(np.pi / 2, color=COLORS["report"], lw=0.9, ls="--", label=r"$\pi/2$")
    steer_ax.set_ylabel(STATE_LABELS[3])
    for ax in axes[0]:
        ax.axvline(reversal, color=COLORS["vehicle"], lw=0.8, ls=":", label="reversal")
        ax.set_xlabel("time [s]")
        ax.legend(loc="lower right", fontsize=8)
    return fig


def sweep_figure(
    sweep: SteeringSweep, *, noisy_ends: ArrayLike, held_end: ArrayLike, held_shift: float
) -> Figure:
    """The steering sweep with, for comparison, input noise and the grid-held input.

    Left: :func:`plot_steering_sweep`'s paths and end points, with the end points of runs
    with input noise (crosses) and of the grid-held input (diamond). Right: the end points'
    distances, with the noise's mean distance (dashed) and the held input's (dotted).

    Parameters
    ----------
    sweep : SteeringSweep
        The runs without noise.
    noisy_ends : array_like, shape (n, 2)
        End points with the scenario's input noise, m.
    held_end : array_like, shape (2,)
        End point with the nominal input held on the grid, m.
    held_shift : float
        Its distance from the sweep's reference end point, m.
    """
    noisy_ends = np.asarray(noisy_ends, dtype=float)
    fig, axes = new_figure(1, 2, height=4.0)
    plot_steering_sweep(axes[0], sweep)
    plane, distance_ax = axes[0]
    plane.plot(*noisy_ends.T, "x", color=COLORS["measurement"], ms=5,
               label=f"with input noise, {len(noisy_ends)} seeds")  # fmt: skip
    plane.plot(*held_end, "D", color=COLORS["derived"], ms=5, label="input held on the grid")
    plane.legend(loc="upper right", fontsize=8)
    noise_shift = np.linalg.norm(noisy_ends - sweep.reference, axis=1).mean()
    distance_ax.axhline(noise_shift, color=COLORS["measurement"], ls="--", lw=1.0,
                        label="input noise (mean)")  # fmt: skip
    distance_ax.axhline(held_shift, color=COLORS["derived"], ls=":", lw=1.2,
                        label="input held on the grid")  # fmt: skip
    distance_ax.legend(loc="upper center", fontsize=8)
    return fig


def local_errors_figure(errors: Sequence[LocalErrors], spread: ArrayLike) -> Figure:
    """Local errors of discrete steps, per state, beside the spread of one step of noise.

    One panel per state, log scale: for each :class:`agv.motion.LocalErrors` the
    discretisation error ``|pieces|`` of every step (a line per method), and, on the steps
    a profile edge cuts, the error of holding the nominal input (``|held|``, of the last
    entry, as markers); the grey line is the noise's spread ``spread``.

    Parameters
    ----------
    errors : sequence of LocalErrors
        One per method, all on the same run.
    spread : array_like, shape (N, 6)
        ``sqrt(diag(D Q D^T))`` per step (:func:`agv.motion.noise_spread`).
    """
    spread = np.asarray(spread, dtype=float)
    colors = {"euler": COLORS["report"], "rk4": COLORS["derived"]}
    names = {"euler": "Euler", "rk4": "RK4"}
    fig, axes = new_figure(3, 2, height=6.4, sharex=True)
    floor = 1e-16
    for index, ax in enumerate(axes.ravel()):
        t = errors[0].t
        ax.semilogy(t, np.maximum(spread[:, index], floor), color=COLORS["vehicle"], lw=2.0,
                    alpha=0.6, label=r"noise spread $\sqrt{(D Q D^\top)_{ii}}$")  # fmt: skip
        for item in errors:
            ax.semilogy(item.t, np.maximum(np.abs(item.pieces[:, index]), floor), lw=0.8,
                        color=colors[item.method],
                        label=f"{names[item.method]} local error")  # fmt: skip
        last = errors[-1]
        ax.semilogy(last.t[last.cut], np.maximum(np.abs(last.held[last.cut, index]), floor),
                    ls="none", marker="v", ms=6, color=COLORS["nominal"],
                    label=f"{names[last.method]} with the held input, cut steps")  # fmt: skip
        ax.set_ylabel(STATE_LABELS[index].replace("$ [", r"$ error [", 1))
    for ax in axes[-1]:
        ax.set_xlabel("time [s] (start of the step)")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=2,
               fontsize=8)  # fmt: skip
    return fig
