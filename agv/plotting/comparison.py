"""The figures and tables of the UKF chapter and of the comparison of the estimators.

* :func:`transform_figure`: a Gaussian pushed through a nonlinear map, its Monte Carlo
  cloud beside the moments of the unscented transform and of a linearisation;
* :func:`angle_mean_figure`: an angle's estimate against the truth, and the plain
  difference a plot of the two shows when one of them is wrapped;
* :func:`rmse_over_time_figure`: the RMSE over runs against time, per state, for several estimators;
* :func:`paired_figure`: one metric of two estimators seed by seed, in several
  configurations;
* :func:`markdown_table`: rows of numbers as a Markdown table;
* :func:`paired_table`: paired comparisons of two estimators, one column per ensemble.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.markers import MarkerStyle
from matplotlib.patches import Ellipse
from numpy.typing import ArrayLike

from agv.metrics import rmse
from agv.plotting.style import COLORS, STATE_LABELS, new_figure
from agv.prose import readable
from agv.statistics import PairedComparison

__all__ = [
    "angle_mean_figure",
    "label_rmse_panels",
    "markdown_table",
    "paired_figure",
    "paired_table",
    "plot_covariance_ellipse",
    "rmse_over_time_figure",
    "transform_figure",
]


#: Markers of the means in :func:`transform_figure`, one per estimate.
_MEAN_MARKERS = ("o", "s", "^", "D", "v")


def _color(label: str, number: int) -> str:
    """The book's colour of an estimator's label, else the cycle's next one."""
    return COLORS.get(label.lower(), f"C{number}")


def plot_covariance_ellipse(
    ax: Axes,
    mean: ArrayLike,
    cov: ArrayLike,
    *,
    sigmas: float = 2.0,
    color: str = "C0",
    label: str | None = None,
    linestyle: str = "-",
    marker: str = "+",
) -> Ellipse:
    """The ellipse ``(p - m)^T C^-1 (p - m) = sigmas^2`` of a 2-D Gaussian, with its mean.

    Parameters
    ----------
    ax : Axes
    mean : array_like, shape (2,)
    cov : array_like, shape (2, 2)
        Symmetric positive definite.
    sigmas : float
        The ellipse's size in standard deviations (its semi-axes are ``sigmas`` times the
        square roots of the eigenvalues).
    color, linestyle
        For the ellipse and the mean's marker.
    label : str, optional
        The legend's label, given to the mean's marker, or to the ellipse if ``marker`` is
        empty.
    marker : str
        The mean's marker; empty for none.

    Returns
    -------
    matplotlib.patches.Ellipse
    """
    mean = np.asarray(mean, dtype=float)
    cov = np.asarray(cov, dtype=float)
    if mean.shape != (2,) or cov.shape != (2, 2):
        raise ValueError(
            f"mean and cov must have shapes (2,) and (2, 2), got {mean.shape}, {cov.shape}"
        )
    eigenvalues, eigenvectors = np.linalg.eigh(cov)
    if eigenvalues[0] <= 0:
        raise ValueError("cov must be positive definite")
    angle = np.degrees(np.arctan2(eigenvectors[1, 1], eigenvectors[0, 1]))
    width, height = 2 * sigmas * np.sqrt(eigenvalues[::-1])
    ellipse = Ellipse(
        tuple(mean), width, height, angle=angle, fill=False, color=color, lw=1.4, ls=linestyle,
        label=None if marker else label,
    )  # fmt: skip
    ax.add_patch(ellipse)
    if marker:
        # The label goes with the mean's marker, so that the legend shows marker and colour.
        # A filled marker is outlined in white; a line marker (+, x) is drawn in the colour.
        edge = "white" if MarkerStyle(marker).is_filled() else color
        ax.plot(*mean, marker, color=color, ms=8, mew=1.0, mec=edge, zorder=5, label=label)
    return ellipse


def transform_figure(
    samples: ArrayLike,
    estimates: Mapping[str, tuple[ArrayLike, ArrayLike]],
    *,
    points: ArrayLike | None = None,
    sigmas: float = 2.0,
    height: float = 4.2,
) -> Figure:
    """Where a Gaussian cloud of states goes under a map, in the plane, and what each
    approximation makes of it.

    Parameters
    ----------
    samples : array_like, shape (N, >=2)
        Images of Monte Carlo draws; columns 0 and 1 are drawn (x and y, m).
    estimates : mapping of label to (mean, cov)
        Means of shape (>=2,) and covariances of shape (>=2, >=2), of which the (x, y)
        part is drawn as a ``sigmas`` ellipse, in the order given.
    points : array_like, shape (M, >=2), optional
        Images of the sigma points.
    sigmas : float
        Size of the ellipses.
    height : float
        Figure height, inches.
    """
    samples = np.asarray(samples, dtype=float)
    figure, axes = new_figure(1, 1, height=height)
    ax = axes[0, 0]
    ax.plot(samples[:, 0], samples[:, 1], ".", color="0.6", ms=1.5, alpha=0.5,
            label=f"{len(samples)} Monte Carlo draws")  # fmt: skip
    for number, (label, (mean, cov)) in enumerate(estimates.items()):
        mean, cov = np.asarray(mean, dtype=float), np.asarray(cov, dtype=float)
        plot_covariance_ellipse(
            ax, mean[:2], cov[:2, :2], sigmas=sigmas, color=f"C{number}",
            label=rf"{label}: mean and ${sigmas:g}\sigma$ ellipse",
            marker=_MEAN_MARKERS[number % len(_MEAN_MARKERS)],
        )  # fmt: skip
    if points is not None:
        points = np.asarray(points, dtype=float)
        ax.plot(points[:, 0], points[:, 1], "o", mfc="none", color=COLORS["truth"], ms=5,
                label=f"the {len(points)} sigma points")  # fmt: skip
    ax.set_xlabel(r"$x$ [m]")
    ax.set_ylabel(r"$y$ [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    return figure


def angle_mean_figure(
    t: ArrayLike,
    truth: ArrayLike,
    estimates: Mapping[str, ArrayLike],
    *,
    symbol: str = r"\psi",
    window: tuple[float, float] | None = None,
    height: float = 3.4,
) -> Figure:
    """An angle's estimates against the truth (left) and their plain differences from the
    truth, not wrapped, as a plot of the two would show them (right).

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    truth : array_like, shape (K,)
        The true angle, rad, as the simulation integrates it (not wrapped).
    estimates : mapping of label to array_like of shape (K,)
        Estimates of the angle, rad.
    symbol : str
        The angle's TeX symbol, for the labels.
    window : (float, float), optional
        The stretch of time shown, s.
    height : float
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    truth = np.asarray(truth, dtype=float)
    figure, axes = new_figure(1, 2, height=height, sharex=True)
    left, right = axes[0]
    left.plot(t, truth, color=COLORS["truth"], lw=2.0, label="truth")
    for number, (label, estimate) in enumerate(estimates.items()):
        estimate = np.asarray(estimate, dtype=float)
        color = f"C{number}"
        left.plot(t, estimate, color=color, lw=1.1, ls="--", label=label)
        right.plot(t, estimate - truth, color=color, lw=1.1, label=label)
    for level in (-np.pi, np.pi):
        left.axhline(level, color="0.5", lw=0.6, ls=":")
    left.set_ylabel(rf"${symbol}$ [rad]")
    right.set_ylabel(rf"$\hat{symbol} - {symbol}$, not wrapped [rad]")
    right.axhline(0.0, color="0.5", lw=0.6)
    for ax in axes[0]:
        ax.set_xlabel("time [s]")
    if window is not None:
        left.set_xlim(*window)
    left.legend(loc="best", fontsize=8)
    right.legend(loc="best", fontsize=8)
    return figure


def label_rmse_panels(axes: np.ndarray, *, log: bool = True) -> None:
    """Label a 3 x 2 grid of per-state RMSE panels: state and unit, time on the bottom row.

    Parameters
    ----------
    axes : numpy.ndarray of Axes, shape (3, 2)
        One panel per state, in the state's order, row by row.
    log : bool
        Logarithmic RMSE axes.
    """
    for index, ax in enumerate(axes.ravel()):
        ax.set_ylabel("RMSE " + STATE_LABELS[index])
        if log:
            ax.set_yscale("log")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")


def rmse_over_time_figure(
    t: ArrayLike,
    errors: Mapping[str, ArrayLike],
    *,
    log: bool = True,
    height: float = 6.4,
) -> Figure:
    """The root mean square error over runs at each time, per state, on a 3 x 2 grid.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    errors : mapping of label to array_like of shape (N, K, 6)
        Each estimator's errors in ``N`` runs (:func:`agv.metrics.errors`); its
        colour is ``COLORS[label.lower()]`` if there is one.
    log : bool
        Logarithmic y axes (the errors span decades between the transient and the rest).
    height : float
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    figure, axes = new_figure(3, 2, height=height, sharex=True)
    for number, (label, error) in enumerate(errors.items()):
        error = np.asarray(error, dtype=float)
        if error.ndim != 3 or error.shape[1:] != (t.size, 6):
            raise ValueError(
                f"errors[{label!r}] must have shape (N, {t.size}, 6), got {error.shape}"
            )
        rms = rmse(error, axis=0)
        for index, ax in enumerate(axes.ravel()):
            ax.plot(t, rms[:, index], color=_color(label, number), lw=1.0, label=label)
    label_rmse_panels(axes, log=log)
    axes[0, 0].legend(loc="upper right", fontsize=8, ncols=2)
    return figure


def paired_figure(
    pairs: Mapping[str, tuple[ArrayLike, ArrayLike]],
    *,
    labels: tuple[str, str],
    quantity: str,
    ncols: int | None = None,
    height: float | None = None,
) -> Figure:
    """One metric of two estimators, run by run, in several configurations.

    Each panel plots the second estimator's value against the first's, one point per run,
    with the diagonal: points below it are runs in which the second did better.

    Parameters
    ----------
    pairs : mapping of panel title to (first, second)
        Arrays of shape (N,), the metric of each estimator in each of ``N`` runs.
    labels : (str, str)
        The two estimators' names.
    quantity : str
        The metric, with its unit, for the axis labels (e.g. ``"RMSE of y [m]"``).
    ncols : int, optional
        Panels per row (all in one row by default).
    height : float, optional
        Figure height, inches (3.2 per row by default).
    """
    ncols = len(pairs) if ncols is None else ncols
    nrows = -(-len(pairs) // ncols)
    figure, axes = new_figure(nrows, ncols, height=3.2 * nrows if height is None else height)
    for ax in axes.ravel()[len(pairs) :]:
        ax.set_visible(False)
    for ax, (title, (first, second)) in zip(axes.ravel(), pairs.items(), strict=False):
        first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
        if first.shape != second.shape or first.ndim != 1:
            raise ValueError(f"pairs[{title!r}] must be two arrays of one shape (N,)")
        better = int(np.sum(second < first))
        ax.plot(first, second, "o", ms=4, color=_color(labels[1], 1),
                label=f"{labels[1]} better in {better} of {first.size}")  # fmt: skip
        span = [min(first.min(), second.min()), max(first.max(), second.max())]
        ax.plot(span, span, color="0.5", lw=0.8, ls="--", label="equal")
        ax.set_title(title)
        ax.set_xlabel(f"{labels[0]}: {quantity}")
        ax.set_ylabel(f"{labels[1]}: {quantity}")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(loc="upper left", fontsize=7)
    return figure


def markdown_table(
    header: Sequence[str],
    rows: Mapping[str | tuple[str, ...], Sequence[float]],
    *,
    fmt: str | Callable[[float], str] = ".2f",
    missing: str = "never",
) -> str:
    """Rows of numbers as a Markdown table, one number per cell.

    Parameters
    ----------
    header : sequence of str
        Column titles: first those of the row labels, then one per number.
    rows : mapping of label (a string or a tuple of strings) to numbers
        Each row's label cells and its numbers.
    fmt : str or callable
        Format spec of the numbers, or a function that writes one.
    missing : str
        What a NaN cell shows.
    """
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, values in rows.items():
        cells = [label] if isinstance(label, str) else list(label)
        write = fmt if callable(fmt) else (lambda value: format(value, fmt))
        cells += [missing if np.isnan(value) else write(value) for value in values]
        if len(cells) != len(header):
            raise ValueError(f"row {label!r} has {len(cells)} cells for {len(header)} columns")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def paired_table(
    comparisons: Mapping[str, PairedComparison],
    labels: tuple[str, str],
    *,
    scale: float = 1e3,
    unit: str = "mm",
) -> str:
    """Paired comparisons of two estimators as a Markdown table, one column per comparison.

    Parameters
    ----------
    comparisons : mapping of str to agv.statistics.PairedComparison
        Column title (an ensemble, a configuration) to the comparison of ``a - b`` there.
    labels : (str, str)
        The names of ``a`` and ``b``.
    scale : float
        Factor from the compared values' unit to ``unit`` (1e3: m to mm).
    unit : str
        The unit of the differences in the table.
    """
    if not comparisons:
        raise ValueError("comparisons must hold at least one comparison")
    first, second = labels
    share = f"{100 * next(iter(comparisons.values())).probability:g} %"

    def signed(value: float) -> str:  # a true minus sign, as the prose writes it
        return f"{scale * value:.1f}".replace("-", "−")

    def interval(low: float, high: float) -> str:
        return f"[{signed(low)}, {signed(high)}]"

    rows = {
        "runs": lambda c: f"{c.runs:,}",
        f"{first} lower in": lambda c: f"{c.a_better:,}",
        f"mean of {first} − {second} [{unit}]": lambda c: signed(c.mean),
        f"its {share} interval (t) [{unit}]": lambda c: interval(c.mean_low, c.mean_high),
        "paired t test, p": lambda c: readable(c.mean_p),
        f"median of {first} − {second} [{unit}]": lambda c: signed(c.median),
        f"its {share} interval (order statistics) [{unit}]": lambda c: interval(
            c.median_low, c.median_high
        ),
        "sign test, p": lambda c: readable(c.sign_p),
        "Wilcoxon signed-rank test, p": lambda c: readable(c.wilcoxon_p),
    }
    lines = ["| | " + " | ".join(comparisons) + " |", "|" + "---|" * (len(comparisons) + 1)]
    for label, write in rows.items():
        lines.append(f"| {label} | " + " | ".join(write(c) for c in comparisons.values()) + " |")
    return "\n".join(lines)
