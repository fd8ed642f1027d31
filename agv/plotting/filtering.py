"""The filter chapters' figures: when a filter acts, what its innovations say, and how
settings compare over many runs.

* :func:`timeline_figure` (and :func:`plot_timeline` for one timing) draws the events of
  :func:`agv.filters.build_timeline`: which samples a filter uses where, where a new grid
  step's input noise enters, and where the nominal input changes as the filter sees it;
* :func:`innovation_figure` (and :func:`plot_innovations`) draws one sensor's innovations
  with the band the filter expects them in;
* :func:`settings_rmse_figure` compares the RMSE of several settings over a batch of runs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from agv.filters.result import FilterResult
from agv.filters.timeline import Timeline, build_timeline
from agv.measurements import Measurements
from agv.model import SENSOR_NAMES
from agv.plotting.style import COLORS, SENSOR_LABELS, STATE_LABELS, new_figure
from agv.scenario import Scenario

__all__ = [
    "TIMELINE_ROWS",
    "innovation_figure",
    "plot_innovations",
    "plot_timeline",
    "settings_rmse_figure",
    "timeline_figure",
]

#: Row labels of the timeline: the four sensors, then the filter's events.
TIMELINE_ROWS = {
    "phi_dot": r"gyroscope $\dot\varphi$",
    "psi": r"encoder $\psi$",
    "x": r"lidar $x$",
    "d_a": r"lidar $\rho$",
}
_EVENTS_ROW = "filter events"
#: A sample counts as used later than taken when the gap exceeds this, s.
_LATE = 1e-9


def plot_timeline(
    ax: Axes,
    timeline: Timeline,
    measurements: Measurements,
    *,
    until: float,
    input_edges: ArrayLike = (),
) -> Axes:
    """The events of one filter timing up to ``until``: one row per sensor, one for events.

    On a sensor's row, a filled marker is a sample at the time the filter uses it; a
    sample used later than it was taken (tick timing) also has a hollow marker at its own
    time, joined to the filled one. The bottom row has the events: squares at grid times,
    where a new step's input noise enters the state, circles at sample times inside a step.
    Faint vertical lines mark the grid, solid red ones the nominal input's edges as the
    filter predicts with them (:meth:`agv.filters.timeline.Timeline.input_edges`), dashed
    ones ``input_edges``.

    Parameters
    ----------
    ax : Axes
    timeline : Timeline
        From :func:`agv.filters.build_timeline`.
    measurements : Measurements
        The samples the timeline was built from (for their own times).
    until : float
        Last time shown, s.
    input_edges : array_like
        The true input edges, s (the scenario's breakpoints), drawn dashed.
    """
    rows = {name: len(SENSOR_NAMES) - index for index, name in enumerate(SENSOR_NAMES)}
    used_t, used_y, own_t, own_y = [], [], [], []
    grid_t, step_t = [], []
    for event in timeline.events:
        if event.time > until:
            break
        (grid_t if event.fresh_noise else step_t).append(event.time)
        for record, sensor in zip(event.records, event.sensors, strict=True):
            used_t.append(event.time)
            used_y.append(rows[sensor])
            own = float(measurements.times[record])
            if event.time - own > _LATE:
                own_t.append(own)
                own_y.append(rows[sensor])
                ax.plot([own, event.time], [rows[sensor]] * 2, color="0.55", lw=0.9)
    for time in grid_t:
        ax.axvline(time, color="0.8", lw=0.6, zorder=0)
    ax.plot(used_t, used_y, "o", ms=5, color=COLORS["measurement"], label="sample, where used")
    if own_t:
        late_label = "sample's own time, if used later"
        ax.plot(own_t, own_y, "o", ms=5, mfc="white", color=COLORS["measurement"], label=late_label)
    ax.plot(grid_t, np.zeros(len(grid_t)), "s", ms=5, color="0.2", label=r"grid time: fresh $w_k$")
    if step_t:
        ax.plot(
            step_t, np.zeros(len(step_t)), "o", ms=5, color="0.5", label="sample time in a step"
        )
    for number, edge in enumerate(e for e in timeline.input_edges() if e <= until):
        label = "input edge, as the filter predicts" if number == 0 else None
        ax.axvline(edge, color=COLORS["report"], lw=1.4, label=label)
    shown_edges = [float(e) for e in np.atleast_1d(input_edges) if 0 < e <= until]
    for number, edge in enumerate(shown_edges):
        label = "input edge, truth" if number == 0 else None
        ax.axvline(edge, color=COLORS["report"], lw=1.0, ls="--", label=label)
    ax.set_yticks([*rows.values(), 0], [*(TIMELINE_ROWS[name] for name in rows), _EVENTS_ROW])
    ax.set_ylim(-0.6, len(SENSOR_NAMES) + 0.6)
    ax.set_xlim(-0.01, until + 0.01)
    ax.grid(False)
    ax.set_xlabel("time [s]")
    return ax


def timeline_figure(
    scenario: Scenario,
    measurements: Measurements,
    *,
    until: float = 0.7,
    height: float = 5.4,
) -> Figure:
    """The events of the exact and of the tick timing, one above the other.

    Parameters
    ----------
    scenario : Scenario
    measurements : Measurements
        One run's (or a batch's) samples.
    until : float
        Last time shown, s.
    height : float
        Figure height, inches.
    """
    figure, axes = new_figure(2, 1, height=height, sharex=True)
    titles = {"exact": "exact timing", "tick": "tick timing (the report's)"}
    for ax, (timing, title) in zip(axes[:, 0], titles.items(), strict=True):
        timeline = build_timeline(scenario, measurements, timing)
        plot_timeline(
            ax, timeline, measurements, until=until, input_edges=scenario.inputs.breakpoints
        )
        ax.set_title(title)
    axes[0, 0].set_xlabel("")
    legend = {}
    for ax in axes[:, 0]:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    figure.legend(legend.values(), legend.keys(), loc="outside lower center", ncols=3, fontsize=8)
    return figure


def plot_innovations(
    ax: Axes,
    result: FilterResult,
    sensor: str,
    *,
    label: str | None = None,
    color: str = COLORS["ekf"],
    sigmas: float = 3.0,
) -> Axes:
    """One sensor's innovations ``z - h(x)`` of a single run, with ``+/- sigmas sqrt(S_ii)``.

    Only the samples the filter used are drawn. ``S_ii`` is the innovation variance the
    filter predicts for that sample: a consistent filter's innovations stay inside the band
    but for about 0.3 % of them (for 3 sigma).

    Parameters
    ----------
    ax : Axes
    result : FilterResult
        A single run's result (not a batch).
    sensor : str
        One of :data:`agv.model.SENSOR_NAMES`.
    label, color
        For the innovations; the band is labelled ``+/- sigmas sqrt(S)`` when they are.
    sigmas : float
        Width of the band in standard deviations.
    """
    if result.runs is not None:
        raise ValueError("plot_innovations draws a single run; pass one run's result")
    if sensor not in SENSOR_LABELS:
        raise ValueError(f"sensor must be one of {tuple(SENSOR_LABELS)}, got {sensor!r}")
    events = result.events
    chosen = (events.sensors == sensor) & events.used
    event_index, slot = np.nonzero(chosen)
    times = events.time[event_index]
    innovation = events.innovation[event_index, slot]
    spread = sigmas * np.sqrt(events.innovation_cov[event_index, slot, slot])
    band_label = None if label is None else rf"$\pm{sigmas:g}\sqrt{{S}}$"
    ax.fill_between(times, -spread, spread, color=color, alpha=0.2, lw=0, label=band_label)
    ax.plot(times, innovation, ".", ms=2.5, color=color, label=label)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"innovation of {SENSOR_LABELS[sensor]}")
    return ax


def innovation_figure(
    results: Mapping[str, FilterResult],
    sensor: str,
    *,
    height: float = 3.4,
) -> Figure:
    """One sensor's innovations for each of several single-run results, side by side.

    Each panel is titled with its result's label and has its own vertical scale; all are
    drawn in the colour of the estimator the first label names (``"EKF, ..."``), with one
    legend below.
    """
    figure, axes = new_figure(1, len(results), height=height)
    first = next(iter(results), "")
    color = COLORS.get(first.split(",")[0].strip().lower(), COLORS["ekf"])
    for ax, (label, result) in zip(axes[0], results.items(), strict=True):
        plot_innovations(ax, result, sensor, label="innovations", color=color)
        ax.set_title(label)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=8)
    return figure


def settings_rmse_figure(
    rmse: Mapping[str, ArrayLike],
    *,
    late: Mapping[str, ArrayLike] | None = None,
    labels: Sequence[str] = ("over the run", "after 10 s"),
    height: float | None = None,
) -> Figure:
    """Per-state RMSE of several settings over a batch of runs, on a log scale.

    For each setting (one row per setting, the first at the top) a dot marks the mean of
    the runs' RMSE and a bar spans the smallest to the largest run's.

    Parameters
    ----------
    rmse : mapping of label to array_like of shape (runs, 6)
        Each run's RMSE of each state, per setting.
    late : mapping of label to array_like of shape (runs, 6), optional
        The same over a later stretch of the run, drawn beside it (same labels).
    labels : pair of str
        Legend entries of ``rmse`` and ``late``.
    height : float, optional
        Figure height, inches; by default it grows with the number of settings.
    """
    names = list(rmse)
    if late is not None and list(late) != names:
        raise ValueError("late must have the same settings as rmse, in the same order")
    series = [(rmse, 0.0, "o", COLORS["derived"], labels[0])]
    if late is not None:
        series.append((late, 0.22, "D", COLORS["nominal"], labels[1]))
    if height is None:
        height = 1.2 + 2 * (0.5 + 0.28 * len(names))
    figure, axes = new_figure(2, 3, height=height, sharey=True)
    rows = -np.arange(len(names), dtype=float)
    for state, ax in enumerate(axes.ravel()):
        for values, offset, marker, color, label in series:
            stacked = np.array([np.asarray(values[name], dtype=float)[:, state] for name in names])
            y = rows - offset
            ax.hlines(y, stacked.min(axis=1), stacked.max(axis=1), color=color, lw=1.2)
            ax.plot(stacked.mean(axis=1), y, marker, ls="none", ms=4.5, color=color, label=label)
        ax.set_xscale("log")
        ax.set_xlabel(f"RMSE of {STATE_LABELS[state]}")
        ax.grid(True, which="major", axis="x", alpha=0.3)
    axes[0, 0].set_yticks(rows, names)
    axes[0, 0].set_ylim(rows[-1] - 0.6, 0.6)
    handles, legend_labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, legend_labels, loc="outside lower center", ncols=2, fontsize=8)
    return figure
