"""The estimator chapters' figures: errors with their uncertainty, estimated paths."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from agv.plotting.style import COLORS, new_figure

__all__ = ["error_figure", "path_figure", "plot_errors", "plot_estimated_path"]

#: Labels of the six estimation errors, with units.
ERROR_LABELS = (
    r"$e_x$ [m]",
    r"$e_y$ [m]",
    r"$e_\theta$ [rad]",
    r"$e_\psi$ [rad]",
    r"$e_{\dot\psi}$ [rad/s]",
    r"$e_{\dot\varphi}$ [rad/s]",
)


def plot_errors(
    axes: np.ndarray,
    t: ArrayLike,
    error: ArrayLike,
    cov: ArrayLike | None = None,
    *,
    label: str | None = None,
    color: str = COLORS["ekf"],
    sigmas: float = 3.0,
) -> np.ndarray:
    """Each state's estimation error against time, with a ``+/- sigmas`` band of the
    estimator's own standard deviation, on six axes.

    Parameters
    ----------
    axes : array of six Axes
    t : array_like, shape (K,)
        Time, s.
    error : array_like, shape (K, 6)
        Estimate minus truth (angles wrapped: :func:`agv.metrics.errors`).
    cov : array_like, shape (K, 6, 6), optional
        The estimator's covariances; the band is drawn if given.
    label, color
        For the error line (the band is labelled ``+/- 3 sigma`` after it).
    sigmas : float
        Width of the band in standard deviations.
    """
    flat = np.asarray(axes).ravel()
    if flat.size != 6:
        raise ValueError(f"axes must hold six axes, got {flat.size}")
    t = np.asarray(t, dtype=float)
    error = np.asarray(error, dtype=float)
    spread = None if cov is None else sigmas * np.sqrt(np.diagonal(cov, axis1=-2, axis2=-1))
    for index, ax in enumerate(flat):
        ax.plot(t, error[:, index], color=color, lw=1.0, label=label)
        if spread is not None:
            band_label = None if label is None else rf"{label} $\pm{sigmas:g}\sigma$"
            ax.fill_between(
                t, -spread[:, index], spread[:, index], color=color, alpha=0.18, lw=0,
                label=band_label,
            )  # fmt: skip
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(ERROR_LABELS[index])
    for ax in np.asarray(axes)[-1].ravel():
        ax.set_xlabel("time [s]")
    return axes


def error_figure(
    t: ArrayLike,
    estimates: Mapping[str, tuple[ArrayLike, ArrayLike | None]],
    *,
    until: float | None = None,
    height: float = 6.4,
) -> Figure:
    """Errors of one or more estimators, each with its band, on a 3 x 2 grid.

    Parameters
    ----------
    t : array_like, shape (K,)
    estimates : mapping of label to (error, cov)
        One entry per estimator; its colour is ``COLORS[label.lower()]`` if there is one.
    until : float, optional
        Last time shown, s (a zoom on the transient).
    height : float
        Figure height, inches.
    """
    figure, axes = new_figure(3, 2, height=height, sharex=True)
    for number, (label, (error, cov)) in enumerate(estimates.items()):
        color = COLORS.get(label.lower(), f"C{number}")
        plot_errors(axes, t, error, cov, label=label, color=color)
    if until is not None:
        axes[0, 0].set_xlim(0.0, until)
        t = np.asarray(t)
        _fit_y_to(axes, t, estimates, until)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    return figure


def _fit_y_to(axes: np.ndarray, t: np.ndarray, estimates: Mapping, until: float) -> None:
    """Scale each panel's y axis to what is visible before ``until``."""
    shown = t <= until
    for index, ax in enumerate(axes.ravel()):
        extent = 0.0
        for error, cov in estimates.values():
            extent = max(extent, np.max(np.abs(np.asarray(error)[shown, index])))
            if cov is not None:
                spread = 3 * np.sqrt(np.asarray(cov)[shown, index, index])
                extent = max(extent, np.max(spread))
        ax.set_ylim(-1.1 * extent, 1.1 * extent)


def plot_estimated_path(
    ax: Axes,
    truth: ArrayLike,
    estimates: Mapping[str, ArrayLike],
    *,
    shown: slice | np.ndarray = slice(None),
) -> Axes:
    """The true path and the estimated ones in the plane.

    Parameters
    ----------
    ax : Axes
    truth : array_like, shape (K, 6)
    estimates : mapping of label to array_like of shape (K, 6)
    shown : slice or boolean array
        Which grid times to draw (a zoom on the first seconds).
    """
    truth = np.asarray(truth, dtype=float)[shown]
    ax.plot(truth[:, 0], truth[:, 1], color=COLORS["truth"], lw=2.0, label="truth")
    ax.plot(*truth[0, :2], "o", color=COLORS["truth"], ms=4)
    for number, (label, states) in enumerate(estimates.items()):
        states = np.asarray(states, dtype=float)[shown]
        color = COLORS.get(label.lower(), f"C{number}")
        ax.plot(states[:, 0], states[:, 1], color=color, lw=1.1, ls="--", label=label)
        ax.plot(*states[0, :2], "x", color=color, ms=5)
    ax.set_xlabel(r"$x$ [m]")
    ax.set_ylabel(r"$y$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    return ax


def path_figure(
    t: ArrayLike,
    truth: ArrayLike,
    estimates: Mapping[str, ArrayLike],
    *,
    zoom_until: float = 3.0,
    height: float = 3.8,
) -> Figure:
    """The whole path beside a zoom on its first ``zoom_until`` seconds."""
    figure, axes = new_figure(1, 2, height=height)
    whole, zoom = axes[0]
    plot_estimated_path(whole, truth, estimates)
    early = np.asarray(t) <= zoom_until
    plot_estimated_path(zoom, truth, estimates, shown=early)
    whole.set_title("the whole run")
    zoom.set_title(f"the first {zoom_until:g} s (x: start of each estimate)")
    whole.legend(loc="best", fontsize=8)
    return figure
