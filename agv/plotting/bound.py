"""The figures of the chapter on the Van Trees bound and observability.

* :func:`bound_figure`: estimators' RMSE against time beside the square root of one or
  more bounds, per state;
* :func:`efficiency_figure`: each estimator's RMSE over the square root of the bound,
  per state, with the bound (1), a target and the Monte Carlo floor;
* :func:`observability_figure`: the scaled observability matrix's smallest singular value
  and condition number along trajectories, beside the normalised errors of y and theta;
* :func:`sign_scatter_figure`: estimates of y against the true y at a few times, run by
  run, with the two lines y-hat = y and y-hat = -y;
* :func:`wrong_sign_figure`: the fraction of runs whose estimate of y has the wrong sign,
  against time (:func:`agv.metrics.wrong_sign_fraction` computes it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from agv import metrics
from agv.plotting.style import COLORS, STATE_LABELS, legend_above, new_figure

__all__ = [
    "bound_figure",
    "efficiency_figure",
    "observability_figure",
    "sign_scatter_figure",
    "wrong_sign_figure",
]

#: Line styles of the bounds in :func:`bound_figure`, in order.
_BOUND_STYLES = ("--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)))
#: Colours of the bounds after the first, which is ``COLORS["bound"]``.
_BOUND_COLORS = ("C4", "C5", "C6", "C8", "C9")


def _palette(labels: Sequence[str]) -> dict[str, str]:
    """A colour per label: the book's for the estimators it names (``COLORS``), and for
    the others the first colours of the cycle that no named one of ``labels`` uses."""
    named = {label: COLORS[label.lower()] for label in labels if label.lower() in COLORS}
    free = iter(color for color in (f"C{i}" for i in range(10)) if color not in named.values())
    return {label: named.get(label) or next(free, "0.3") for label in labels}


def _series(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array


def _state_axes(states: Sequence[int], height: float | None, **options) -> tuple[Figure, list]:
    """A figure with one axes per state: 2 columns for more than 3 states, else one row."""
    states = list(states)
    if not states or not all(0 <= state < 6 for state in states):
        raise ValueError(f"states must be indices in 0..5, got {states}")
    ncols = 2 if len(states) > 3 else len(states)
    nrows = -(-len(states) // ncols)
    default = 2.2 * nrows if nrows > 1 else 2.8
    figure, axes = new_figure(nrows, ncols, height=height or default, sharex=True, **options)
    for ax in axes.ravel()[len(states) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    if nrows > 1 and len(states) % ncols:  # the last row is short: label the axes above
        axes[-2, -1].xaxis.set_tick_params(labelbottom=True)
        axes[-2, -1].set_xlabel("time [s]")
    return figure, list(axes.ravel()[: len(states)])


def _legend(figure: Figure, ax) -> None:
    """The entries of ``ax`` as one legend above the panels, where it hides no curve."""
    handles, labels = ax.get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside upper center", fontsize=7,
                  ncols=min(4, len(labels)), frameon=False)  # fmt: skip


def bound_figure(
    t: ArrayLike,
    rmse: Mapping[str, ArrayLike],
    bounds: Mapping[str, ArrayLike],
    *,
    band: tuple[str, ArrayLike] | None = None,
    states: Sequence[int] = range(6),
    height: float | None = None,
) -> Figure:
    """Estimators' RMSE (solid) beside the square roots of bounds (broken), per state.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    rmse : mapping of label to array_like of shape (K, 6)
        Each estimator's RMSE over runs at each time; its colour is
        ``COLORS[label.lower()]`` if there is one. May be empty.
    bounds : mapping of label to array_like of shape (K, 6)
        Square roots of the diagonals of bounds (:attr:`agv.van_trees.VanTreesBound.std`).
    band : (str, array_like of shape (K, 6, 2)), optional
        A label and a shaded range, e.g. the Monte Carlo error of the first bound.
    states : sequence of int
        The states drawn, one panel each.
    height : float, optional
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    shape = (t.size, 6)
    figure, axes = _state_axes(states, height)
    if band is not None:
        label, values = band
        values = _series(values, "band", (*shape, 2))
        for ax, state in zip(axes, states, strict=True):
            ax.fill_between(t, values[:, state, 0], values[:, state, 1], color="0.85",
                            lw=0, label=label)  # fmt: skip
    colors = _palette(list(rmse))
    for label, values in rmse.items():
        values = _series(values, f"rmse[{label!r}]", shape)
        for ax, state in zip(axes, states, strict=True):
            ax.plot(t, values[:, state], color=colors[label], lw=1.0, label=label)
    for number, (label, values) in enumerate(bounds.items()):
        values = _series(values, f"bounds[{label!r}]", shape)
        color = COLORS["bound"] if number == 0 else _BOUND_COLORS[(number - 1) % 5]
        style = _BOUND_STYLES[number % len(_BOUND_STYLES)]
        for ax, state in zip(axes, states, strict=True):
            ax.plot(t, values[:, state], color=color, ls=style, lw=1.3, label=label)
    for ax, state in zip(axes, states, strict=True):
        ax.set_ylabel(STATE_LABELS[state])
        ax.set_yscale("log")
    _legend(figure, axes[0])
    return figure


def efficiency_figure(
    t: ArrayLike,
    ratios: Mapping[str, ArrayLike],
    *,
    states: Sequence[int] = range(6),
    target: float | None = None,
    floor: float | None = None,
    height: float | None = None,
) -> Figure:
    """Each estimator's RMSE over the square root of the bound, per state, against time.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    ratios : mapping of label to array_like of shape (K, 6)
        RMSE / sqrt(bound) of each estimator, per state.
    states : sequence of int
        The states drawn, one panel each.
    target : float, optional
        A ratio to reach, drawn as a dashed line.
    floor : float, optional
        The ratio below which an RMSE is below the bound by more than the Monte Carlo
        spread allows, drawn as a dotted line.
    height : float, optional
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    figure, axes = _state_axes(states, height)
    colors = _palette(list(ratios))
    for label, values in ratios.items():
        values = _series(values, f"ratios[{label!r}]", (t.size, 6))
        for ax, state in zip(axes, states, strict=True):
            ax.plot(t, values[:, state], color=colors[label], lw=1.0, label=label)
    for ax, state in zip(axes, states, strict=True):
        ax.axhline(1.0, color=COLORS["bound"], lw=1.2, label="the bound")
        if target is not None:
            ax.axhline(target, color=COLORS["target"], lw=1.0, ls="--", label=f"target {target:g}")
        if floor is not None:
            ax.axhline(floor, color=COLORS["bound"], lw=1.0, ls=":", label="Monte Carlo floor")
        ax.set_ylabel("RMSE / bound, " + STATE_LABELS[state].split(" [")[0] + " [-]")
        ax.set_yscale("log")
    _legend(figure, axes[0])
    return figure


def observability_figure(
    t: ArrayLike,
    smallest: Mapping[str, ArrayLike],
    condition: Mapping[str, ArrayLike],
    normalised: Mapping[str, ArrayLike],
    band: ArrayLike,
    *,
    height: float = 5.0,
) -> Figure:
    """How well the sensors see the state (left) beside how honest the filters are about
    ``y`` and ``theta`` (right).

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    smallest, condition : mapping of label to array_like of shape (K,)
        The scaled observability matrix's smallest singular value and its condition
        number along trajectories (:class:`agv.observability.LocalObservability`);
        zero and infinite values are left out of the logarithmic axes.
    normalised : mapping of label to array_like of shape (K, 6)
        Each filter's mean over runs of ``e_i^2 / P_ii``
        (:meth:`agv.montecarlo.MonteCarlo.normalised_errors`).
    band : array_like, shape (2,)
        The 95 % band of that mean for a consistent filter.
    height : float
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    lower, upper = np.asarray(band, dtype=float)
    colors = _palette(list(normalised))
    figure, axes = new_figure(2, 2, height=height, sharex=True)
    for column, (values, name) in enumerate(((smallest, "smallest"), (condition, "condition"))):
        ax = axes[column, 0]
        for number, (label, series) in enumerate(values.items()):
            series = _series(series, f"{name}[{label!r}]", (t.size,))
            shown = np.where((series > 0) & np.isfinite(series), series, np.nan)
            ax.plot(t, shown, color=f"C{number + 4}", lw=1.1, label=label)
        ax.set_yscale("log")
    axes[0, 0].set_ylabel("smallest singular value [-]")
    axes[1, 0].set_ylabel("condition number [-]")
    axes[0, 0].legend(loc="lower right", fontsize=7)
    for row, (state, symbol) in enumerate(((1, "y"), (2, r"\theta"))):
        ax = axes[row, 1]
        ax.axhspan(lower, upper, color="0.85", lw=0, label="95 % band, consistent")
        for label, series in normalised.items():
            series = _series(series, f"normalised[{label!r}]", (t.size, 6))
            ax.plot(t, series[:, state], color=colors[label], lw=1.0, label=label)
        ax.set_ylabel(rf"mean $e_{{{symbol}}}^2 / P_{{{symbol}{symbol}}}$ [-]")
        ax.set_yscale("log")
    axes[0, 1].legend(loc="upper right", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return figure


def sign_scatter_figure(
    t: ArrayLike,
    truth: ArrayLike,
    estimates: Mapping[str, ArrayLike],
    times: Sequence[float],
    *,
    height: float | None = None,
) -> Figure:
    """Estimates of ``y`` against the true ``y``, one point per run, at a few times.

    One row per estimator, one column per time, with the lines ``y-hat = y`` (the
    right sign) and ``y-hat = -y`` (the mirror image).

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    truth : array_like, shape (N, K)
        The true ``y`` of each run, m.
    estimates : mapping of label to array_like of shape (N, K)
        Each estimator's ``y``, m.
    times : sequence of float
        When to draw, s (the nearest grid time).
    height : float, optional
        Figure height, inches (2.2 per row by default).
    """
    t = np.asarray(t, dtype=float)
    truth = np.asarray(truth, dtype=float)
    if truth.ndim != 2 or truth.shape[1] != t.size:
        raise ValueError(f"truth must have shape (N, {t.size}), got {truth.shape}")
    indices = [int(np.argmin(np.abs(t - time))) for time in times]
    rows = len(estimates)
    figure, axes = new_figure(rows, len(indices), height=height or 2.2 * rows + 0.4)
    colors = _palette(list(estimates))
    for row, (label, estimate) in zip(axes, estimates.items(), strict=True):
        estimate = _series(estimate, f"estimates[{label!r}]", truth.shape)
        for ax, k in zip(row, indices, strict=True):
            span = 1.05 * np.max(np.abs(truth[:, k]))
            ax.plot([-span, span], [-span, span], color="0.4", lw=0.8, ls="--",
                    label=r"$\hat y = y$")  # fmt: skip
            ax.plot([-span, span], [span, -span], color=COLORS["report"], lw=0.8, ls=":",
                    label=r"$\hat y = -y$")  # fmt: skip
            ax.plot(truth[:, k], estimate[:, k], ".", ms=2.0, color=colors[label],
                    label="runs")  # fmt: skip
            ax.set_title(f"{label}, t = {t[k]:g} s", fontsize=9)
            ax.set_xlim(-span, span)
            ax.set_ylim(-span, span)
            ax.set_aspect("equal")
            ax.set_xlabel(r"$y$ [m]")
        row[0].set_ylabel(r"$\hat y$ [m]")
    legend_above(figure, axes[0], markerscale=4.0)
    return figure


def wrong_sign_figure(
    t: ArrayLike,
    truth: ArrayLike,
    estimates: Mapping[str, ArrayLike],
    *,
    threshold: float,
    until: float | None = None,
    height: float = 3.0,
) -> Figure:
    """The fraction of runs whose estimate of ``y`` has the wrong sign, against time.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    truth : array_like, shape (N, K)
        The true ``y`` of each run, m.
    estimates : mapping of label to array_like of shape (N, K)
        Each estimator's ``y``, m, or its sign alone (-1, 0, 1).
    threshold : float
        See :func:`agv.metrics.wrong_sign_fraction`.
    until : float, optional
        The last time shown, s.
    height : float
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    figure, axes = new_figure(1, 1, height=height)
    ax = axes[0, 0]
    ax.axhline(0.5, color="0.5", lw=0.8, ls="--", label="a coin toss")
    colors = _palette(list(estimates))
    for label, estimate in estimates.items():
        fraction = metrics.wrong_sign_fraction(truth, estimate, threshold)
        if fraction.shape != t.shape:
            raise ValueError(f"estimates[{label!r}] must have {t.size} times")
        ax.plot(t, fraction, color=colors[label], lw=1.2, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"runs with the wrong sign of $\hat y$ [-]")
    ax.set_ylim(0.0, 0.7)
    if until is not None:
        ax.set_xlim(t[0], until)
    ax.legend(loc="upper right", fontsize=8)
    return figure
