"""The figures of the chapter from Bayes to the Kalman filter.

* :func:`conditioning_figure`: a joint Gaussian of a state and its measurement, sliced at
  the measured value, beside the prior, the measurement's own say and the posterior;
* :func:`linear_errors_figure`: a linear filter's errors on chosen states, with its band;
* :func:`spread_figure`: the standard deviations of a filter and a smoother over time;
* :func:`approximation_figure`: a nonlinear measurement's true joint (a sample cloud)
  beside the Gaussians the EKF and the UKF put in its place, and the posteriors.

Each legend sits above the panels, off the data.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from agv.conditioning import gaussian_density
from agv.plotting.comparison import plot_covariance_ellipse
from agv.plotting.estimation import ERROR_LABELS
from agv.plotting.style import COLORS, STATE_LABELS, legend_above, new_figure

__all__ = [
    "approximation_figure",
    "conditioning_figure",
    "linear_errors_figure",
    "spread_figure",
]

#: The colours of a belief's three stages.
BELIEF_COLORS = {
    "joint": "0.2",
    "prior": "0.6",
    "measurement": COLORS["measurement"],
    "posterior": "C0",
}
#: The colours of the two approximations and of the exact answer.
APPROXIMATION_COLORS = {"EKF": COLORS["ekf"], "UKF": COLORS["ukf"], "exact": COLORS["truth"]}


def _density_axis(ax: Axes, label: str, unit: str) -> None:
    ax.set_xlabel(label)
    ax.set_ylabel(f"density [{unit}]")
    ax.set_ylim(bottom=0.0)


def _range(mean: float, std: float, sigmas: float = 4.0) -> np.ndarray:
    return np.linspace(mean - sigmas * std, mean + sigmas * std, 400)


def conditioning_figure(
    joint_mean: ArrayLike,
    joint_cov: ArrayLike,
    z: float,
    posterior: tuple[float, float],
    measurement: tuple[float, float],
    *,
    labels: tuple[str, str] = (r"wheel speed $\dot\varphi$ [rad/s]", r"gyroscope's $z$ [rad/s]"),
    symbol: str = r"\dot\varphi",
    density_unit: str = "s/rad",
    height: float = 3.4,
) -> Figure:
    """Conditioning a Gaussian pair ``(x, z)`` on ``z``, in two panels.

    Left: the joint's 1- and 2-sigma ellipses, the measured value ``z`` as a line and
    the conditional mean of ``x`` for every ``z`` (a straight line through the joint's
    mean); right: the densities of ``x``: the prior, what the sample says on its own and
    the posterior.

    Parameters
    ----------
    joint_mean : array_like, shape (2,)
    joint_cov : array_like, shape (2, 2)
    z : float
        The measured value.
    posterior : (mean, variance)
        Of ``x`` given ``z``.
    measurement : (mean, variance)
        What the sample alone says of ``x`` (for ``z = x + v``: ``(z, R)``).
    labels : (str, str)
        Axis labels of ``x`` and ``z``, with units.
    symbol : str
        The TeX symbol of ``x``, for the legend.
    density_unit : str
        The unit of a density of ``x``, the inverse of its unit.
    """
    mean = np.asarray(joint_mean, dtype=float)
    cov = np.asarray(joint_cov, dtype=float)
    figure, axes = new_figure(1, 2, height=height)
    joint, densities = axes[0]
    for sigmas, style, label in ((1.0, "-", r"joint, 1$\sigma$ and 2$\sigma$"), (2.0, "--", None)):
        plot_covariance_ellipse(
            joint, mean, cov, sigmas=sigmas, color=BELIEF_COLORS["joint"], linestyle=style,
            label=label, marker="",
        )  # fmt: skip
    spread = 2.5 * np.sqrt(np.diag(cov))
    z_values = np.linspace(mean[1] - spread[1], mean[1] + spread[1], 2)
    slope = cov[0, 1] / cov[1, 1]
    joint.plot(
        mean[0] + slope * (z_values - mean[1]), z_values, color=BELIEF_COLORS["posterior"],
        lw=0.9, ls=":", label=rf"mean of ${symbol}$ given $z$",
    )  # fmt: skip
    joint.axhline(z, color=BELIEF_COLORS["measurement"], lw=1.0, label=r"measured $z$")
    joint.plot(posterior[0], z, "o", color=BELIEF_COLORS["posterior"], ms=5, label="posterior")
    joint.set_xlabel(labels[0])
    joint.set_ylabel(labels[1])
    joint.set_xlim(mean[0] - spread[0], mean[0] + spread[0])
    joint.set_ylim(mean[1] - spread[1], mean[1] + spread[1])
    x = _range(mean[0], np.sqrt(cov[0, 0]))
    for name, (m, variance) in (
        ("prior", (mean[0], cov[0, 0])),
        ("measurement", measurement),
        ("posterior", posterior),
    ):
        label = {"prior": "prior", "measurement": "the sample alone", "posterior": "posterior"}
        densities.plot(
            x, gaussian_density(x, m, variance), color=BELIEF_COLORS[name], label=label[name]
        )
    _density_axis(densities, labels[0], density_unit)
    legend_above(figure, [joint, densities])
    return figure


def linear_errors_figure(
    t: ArrayLike,
    truth: ArrayLike,
    estimates: Mapping[str, tuple[ArrayLike, ArrayLike]],
    *,
    states: Sequence[int] = (0, 5),
    sigmas: float = 2.0,
    height: float = 4.2,
) -> Figure:
    """Estimation errors of chosen states, one row each, with each estimator's band.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    truth : array_like, shape (K, n)
    estimates : mapping of label to (mean (K, n), cov (K, n, n))
        The colour of an estimator is ``COLORS[label.lower()]`` if there is one.
    states : sequence of int
        Which states, by index into :data:`agv.model.STATE_NAMES`.
    sigmas : float
        Half-width of the band in standard deviations.
    """
    t = np.asarray(t, dtype=float)
    truth = np.asarray(truth, dtype=float)
    figure, axes = new_figure(len(states), 1, height=height, sharex=True)
    for number, (label, (mean, cov)) in enumerate(estimates.items()):
        color = COLORS.get(label.lower(), f"C{number}")
        error = np.asarray(mean, dtype=float) - truth
        spread = sigmas * np.sqrt(np.diagonal(np.asarray(cov, dtype=float), axis1=-2, axis2=-1))
        for ax, state in zip(axes[:, 0], states, strict=True):
            ax.plot(t, error[:, state], color=color, lw=1.0, label=f"{label} error")
            ax.fill_between(
                t, -spread[:, state], spread[:, state], color=color, alpha=0.18, lw=0,
                label=rf"{label} $\pm{sigmas:g}\sigma$",
            )  # fmt: skip
    for ax, state in zip(axes[:, 0], states, strict=True):
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(ERROR_LABELS[state])
    axes[-1, 0].set_xlabel("time [s]")
    legend_above(figure, axes[:, 0])
    return figure


def spread_figure(
    t: ArrayLike,
    covariances: Mapping[str, ArrayLike],
    *,
    states: Sequence[int] = (0, 5),
    height: float = 4.2,
) -> Figure:
    """Standard deviations of chosen states against time, on a log scale, one row each.

    Parameters
    ----------
    t : array_like, shape (K,)
    covariances : mapping of label to array_like of shape (K, n, n)
    states : sequence of int
    """
    t = np.asarray(t, dtype=float)
    figure, axes = new_figure(len(states), 1, height=height, sharex=True)
    for number, (label, cov) in enumerate(covariances.items()):
        color = COLORS.get(label.lower(), f"C{number}")
        std = np.sqrt(np.diagonal(np.asarray(cov, dtype=float), axis1=-2, axis2=-1))
        for ax, state in zip(axes[:, 0], states, strict=True):
            ax.semilogy(t, std[:, state], color=color, label=label)
    for ax, state in zip(axes[:, 0], states, strict=True):
        name, unit = STATE_LABELS[state].split(" ")
        ax.set_ylabel(rf"std. dev. of {name} {unit}")
    axes[-1, 0].set_xlabel("time [s]")
    legend_above(figure, axes[:, 0])
    return figure


def approximation_figure(
    samples: ArrayLike,
    joints: Mapping[str, tuple[ArrayLike, ArrayLike]],
    z: float,
    grid: ArrayLike,
    exact: ArrayLike,
    posteriors: Mapping[str, tuple[float, float]],
    truth: float,
    *,
    labels: tuple[str, str] = (r"position $x$ [cm]", r"range $\rho$ read [cm]"),
    scale: float = 100.0,
    density_unit: str = "1/cm",
    height: float = 3.4,
) -> Figure:
    """Two Gaussian stand-ins for a non-Gaussian joint, and what conditioning them gives.

    Left: a cloud of draws of ``(x, z)`` and the 2-sigma ellipse of each Gaussian in
    ``joints``, with the measured ``z``; right: the exact posterior density on ``grid``
    and each Gaussian posterior, with the true ``x``.

    Parameters
    ----------
    samples : array_like, shape (N, 2)
        Draws of ``(x, z)`` from the prior and the noise.
    joints : mapping of label to (mean (2,), cov (2, 2))
    z : float
    grid, exact : array_like, shape (k,)
        Values of ``x`` and the exact posterior density there.
    posteriors : mapping of label to (mean, variance)
    truth : float
        The true ``x``.
    labels : (str, str)
        Axis labels of ``x`` and ``z``, with the units they are drawn in.
    scale : float
        The drawn unit per unit of the data (100: data in metres, drawn in centimetres);
        the densities are divided by it.
    density_unit : str
        The unit of a density of ``x`` as drawn.
    """
    samples = scale * np.asarray(samples, dtype=float)
    figure, axes = new_figure(1, 2, height=height)
    joint, densities = axes[0]
    joint.plot(
        samples[:, 0], samples[:, 1], ".", color="0.6", ms=1.5, alpha=0.5,
        label=r"draws of $(x, z)$", rasterized=True,
    )  # fmt: skip
    for label, (mean, cov) in joints.items():
        plot_covariance_ellipse(
            joint, scale * np.asarray(mean, dtype=float), scale**2 * np.asarray(cov, dtype=float),
            sigmas=2.0, color=APPROXIMATION_COLORS[label], label=rf"{label}'s Gaussian, 2$\sigma$",
            marker="",
        )  # fmt: skip
    joint.axhline(scale * z, color=BELIEF_COLORS["measurement"], lw=1.0, label=r"measured $z$")
    joint.set_xlabel(labels[0])
    joint.set_ylabel(labels[1])
    grid = np.asarray(grid, dtype=float)
    drawn = scale * grid
    densities.plot(
        drawn, np.asarray(exact) / scale, color=APPROXIMATION_COLORS["exact"], lw=1.6,
        label="exact",
    )  # fmt: skip
    for label, (mean, variance) in posteriors.items():
        densities.plot(
            drawn, gaussian_density(grid, mean, variance) / scale,
            color=APPROXIMATION_COLORS[label], ls="--", label=f"{label}'s posterior",
        )  # fmt: skip
    densities.axvline(scale * truth, color="0.35", lw=0.8, ls=":", label="true $x$")
    _density_axis(densities, labels[0], density_unit)
    legend_above(figure, [joint, densities])
    return figure
