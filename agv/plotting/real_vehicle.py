"""The real-vehicle chapter's figures: the Plaza runs, their ranges, the learnt bias, the
estimators' errors and the batch peer beside the smoothers."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from agv.plotting.style import COLORS, new_figure

__all__ = [
    "likelihood_surface_figure",
    "plaza_map_figure",
    "pose_error_figure",
    "range_residual_figure",
    "smoother_comparison_figure",
]

#: Labels of the three pose errors, with units.
POSE_ERROR_LABELS = (r"$e_x$ [m]", r"$e_y$ [m]", r"$e_\theta$ [rad]")
#: Colours for what the book's palette has no role for (the batch peer, dead reckoning...),
#: none of them a role's colour.
OTHER_COLORS = ("C5", "C6", "C7", "C8")


def _color(label: str, number: int) -> str:
    """The role's colour of ``label`` if it has one, else the ``number``-th other colour."""
    return COLORS.get(label.lower(), OTHER_COLORS[number % len(OTHER_COLORS)])


def plaza_map_figure(
    beacons: Mapping[str, tuple[float, float]],
    truth: ArrayLike,
    paths: Mapping[str, ArrayLike],
    *,
    height: float = 4.6,
) -> Figure:
    """A run in the plane: the beacons, the ground truth and other paths.

    Parameters
    ----------
    beacons : mapping of str to (x, y)
        Each range sensor's beacon, m; labelled by the name's last part (its id).
    truth : array_like, shape (M, >= 2)
        The ground truth's positions, m.
    paths : mapping of label to array_like of shape (K, >= 2)
        Dead reckoning, estimates, ...; coloured by ``COLORS[label.lower()]`` where known.
    """
    figure, axes = new_figure(height=height)
    ax = axes[0, 0]
    truth = np.asarray(truth, dtype=float)
    ax.plot(truth[:, 0], truth[:, 1], color=COLORS["truth"], lw=1.6, label="ground truth")
    for number, (label, path) in enumerate(paths.items()):
        path = np.asarray(path, dtype=float)
        color = _color(label, number)
        ax.plot(path[:, 0], path[:, 1], color=color, lw=1.0, ls="--", label=label)
    places = np.array(list(beacons.values()))
    ax.plot(places[:, 0], places[:, 1], "^", color=COLORS["measurement"], ms=8, label="beacon")
    for name, (x, y) in beacons.items():
        ax.annotate(name.rsplit("_", 1)[-1], (x, y), textcoords="offset points", xytext=(5, 5))
    ax.plot(*truth[0, :2], "o", color=COLORS["truth"], ms=5)
    ax.set_xlabel(r"$x$ [m]")
    ax.set_ylabel(r"$y$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    return figure


def range_residual_figure(
    distances: Mapping[str, ArrayLike],
    ranges: Mapping[str, ArrayLike],
    *,
    scale: float | None = None,
    height: float = 3.4,
) -> Figure:
    """Each beacon's range minus the true distance, against the distance.

    Parameters
    ----------
    distances, ranges : mapping of sensor name to array_like
        The distance from the ground truth to the beacon, m, and the range read, m.
    scale : float, optional
        A range scale ``s`` whose line ``(s - 1) d`` is drawn.
    """
    figure, axes = new_figure(height=height)
    ax = axes[0, 0]
    largest = 0.0
    for number, name in enumerate(distances):
        distance = np.asarray(distances[name], dtype=float)
        ax.plot(distance, np.asarray(ranges[name]) - distance, ".", ms=2, alpha=0.5,
                color=f"C{number}", label=f"beacon {name.rsplit('_', 1)[-1]}")  # fmt: skip
        largest = max(largest, float(distance.max()))
    if scale is not None:
        line = np.array([0.0, largest])
        ax.plot(line, (scale - 1.0) * line, color=COLORS["truth"], lw=1.4,
                label=rf"$(s_\rho - 1)\,d$, $s_\rho$ = {scale:.3f}")  # fmt: skip
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("distance to the beacon $d$ [m]")
    ax.set_ylabel("range $-$ distance [m]")
    ax.legend(loc="upper left", fontsize=8, markerscale=4)
    return figure


def likelihood_surface_figure(
    scales: ArrayLike,
    biases: ArrayLike,
    log_likelihood: ArrayLike,
    *,
    height: float = 3.6,
    levels: ArrayLike = (-1000, -300, -100, -30, -10, -3),
) -> Figure:
    """The log-likelihood over a range scale and a common range bias, relative to its
    maximum, with the maximum and the best bias alone (scale 1) marked.

    Parameters
    ----------
    scales : array_like, shape (S,)
    biases : array_like, shape (B,)
        Bias, m.
    log_likelihood : array_like, shape (S, B)
    levels : sequence of float
        Contour levels of the log-likelihood below the maximum.
    """
    scales = np.asarray(scales, dtype=float)
    biases = np.asarray(biases, dtype=float)
    surface = np.asarray(log_likelihood, dtype=float)
    relative = surface - surface.max()
    figure, axes = new_figure(height=height)
    ax = axes[0, 0]
    filled = ax.contourf(biases, scales, np.maximum(relative, min(levels) * 3),
                         levels=[min(levels) * 3, *levels, 0.0], cmap="viridis")  # fmt: skip
    figure.colorbar(filled, ax=ax, label="log-likelihood $-$ its maximum")
    i, j = np.unravel_index(np.argmax(surface), surface.shape)
    ax.plot(biases[j], scales[i], "*", color="white", mec="black", ms=12,
            label=rf"maximum: $s_\rho$ = {scales[i]:.3f}, "
            rf"$c_\rho$ = {biases[j]:.2f} m")  # fmt: skip
    unit = int(np.argmin(np.abs(scales - 1.0)))
    best = int(np.argmax(surface[unit]))
    ax.plot(biases[best], scales[unit], "o", color="white", mec="black", ms=7,
            label=rf"bias alone: $c_\rho$ = {biases[best]:.2f} m, "
            f"{-relative[unit, best]:.0f} lower")  # fmt: skip
    ax.set_xlabel(r"range bias $c_\rho$ [m]")
    ax.set_ylabel(r"range scale $s_\rho$ [-]")
    ax.legend(loc="upper right", fontsize=8)
    return figure


def pose_error_figure(
    t: ArrayLike,
    estimates: Mapping[str, tuple[ArrayLike, ArrayLike | None]],
    *,
    sigmas: float = 3.0,
    height: float = 5.2,
) -> Figure:
    """Each estimator's pose error against time, with its ``+/- sigmas`` band.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    estimates : mapping of label to (error, cov)
        Error, shape (K, 3), heading wrapped; covariance (K, 3, 3) or None.
    """
    figure, axes = new_figure(3, 1, height=height, sharex=True)
    t = np.asarray(t, dtype=float)
    for number, (label, (error, cov)) in enumerate(estimates.items()):
        color = _color(label, number)
        error = np.asarray(error, dtype=float)
        for index, ax in enumerate(axes[:, 0]):
            ax.plot(t, error[:, index], color=color, lw=0.8, label=label)
            if cov is not None:
                spread = sigmas * np.sqrt(np.asarray(cov, dtype=float)[:, index, index])
                ax.fill_between(t, -spread, spread, color=color, alpha=0.18, lw=0,
                                label=rf"{label} $\pm{sigmas:g}\sigma$")  # fmt: skip
    for index, ax in enumerate(axes[:, 0]):
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(POSE_ERROR_LABELS[index])
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].legend(loc="upper right", fontsize=8, ncol=2)
    return figure


def smoother_comparison_figure(
    results: Mapping[str, Mapping[str, float]],
    *,
    reference: str,
    height: float = 3.2,
) -> Figure:
    """Position RMSE of each estimator on each run, and its ratio to a reference's.

    Parameters
    ----------
    results : mapping of run name to (mapping of estimator label to RMSE, m)
        The same estimators on every run.
    reference : str
        The estimator the ratios are taken against (GTSAM's batch solution).
    """
    runs = list(results)
    labels = list(results[runs[0]])
    if reference not in labels:
        raise ValueError(f"reference {reference!r} is not among the estimators {labels}")
    figure, axes = new_figure(1, 2, height=height)
    width = 0.8 / len(labels)
    positions = np.arange(len(runs))
    for number, label in enumerate(labels):
        color = _color(label, number)
        values = np.array([results[run][label] for run in runs], dtype=float)
        ratios = values / np.array([results[run][reference] for run in runs])
        offset = positions + (number - (len(labels) - 1) / 2) * width
        axes[0, 0].bar(offset, values, width, color=color, label=label)
        # Ratios near 1 as points: a bar from 0 would hide their differences.
        axes[0, 1].plot(offset, ratios, "o", color=color, ms=7, label=label)
    axes[0, 1].axhline(1.0, color="0.3", lw=0.8)
    for ax in axes[0]:
        ax.set_xticks(positions, runs)
    axes[0, 0].set_ylabel("position RMSE [m]")
    axes[0, 1].set_ylabel(f"RMSE / {reference}'s [-]")
    axes[0, 0].legend(loc="upper left", fontsize=8)
    return figure
