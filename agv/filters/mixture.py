"""Gaussian sums: a filter run on several components of the prior, weighed by the data.

When the prior is wide where the model is strongly nonlinear, one Gaussian cannot follow
the posterior. On the case study this is the heading: the vehicle starts at the origin
with ``theta = 0``, where the lidar's ``x`` and range fix the heading only to second order
(a small ``theta`` and ``-theta`` give the same readings until the vehicle turns), and a
filter linearised about a heading 10 degrees off claims information it does not have.

The Gaussian sum filter (Alspach and Sorenson 1972) writes the prior as a mixture of
narrower Gaussians, here split along the heading,

    N(x_0, P_0) ~ sum_c w_c N(x_0 + mu_c e_theta, P_0 - (sigma^2 - sigma_c^2) e_theta e_theta^T),

runs one filter per component (all of them as one batch), and weighs each by how well it
predicted the data: ``w_c(k) ~ w_c p(z_1:k | c)``, the product of its innovations'
densities. Since a component is a hypothesis about the start, fixed in time, the filtered
and smoothed densities are the mixtures of the components' ones with these weights (the
smoothed ones with the final weights). The estimate reported is the mixture's mean and
covariance (moment matching), which is what NEES tests.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agv._checks import count
from agv.filters.gaussian import log_sum_exp, symmetrize, wrap
from agv.filters.problem import initial_covariance, initial_means
from agv.filters.result import FilterResult
from agv.measurements import Measurements
from agv.scenario import Scenario

#: The state that :func:`split` divides: the heading theta.
SPLIT_STATE = 2
#: Each component's standard deviation on the heading, as a fraction of the prior's.
COMPONENT_RATIO = 0.25
#: The components' means span this many (reduced) standard deviations on each side.
SPAN = 3.0


def split(
    components: int, ratio: float = COMPONENT_RATIO
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """A standard normal as a sum of ``components`` narrower Gaussians.

    The means are equally spaced over ``+/- SPAN`` standard deviations of the means'
    spread, the weights are the Gaussian density there (normalised), and the spread is
    scaled so that the mixture has exactly mean 0 and variance 1.

    Parameters
    ----------
    components : int
        ``K``, at least 1 (1 returns the Gaussian itself).
    ratio : float
        Each component's standard deviation, in (0, 1).

    Returns
    -------
    means : numpy.ndarray, shape (K,)
    weights : numpy.ndarray, shape (K,)
    std : float
        The components' standard deviation (``ratio``, or 1 for one component).
    """
    count(components, "components")
    if not 0 < ratio < 1:
        raise ValueError(f"ratio must be in (0, 1), got {ratio}")
    if components == 1:
        return np.zeros(1), np.ones(1), 1.0
    grid = np.linspace(-SPAN, SPAN, components)
    weights = np.exp(-0.5 * grid**2)
    weights /= weights.sum()
    spread = np.sqrt((1 - ratio**2) / np.sum(weights * grid**2))
    return grid * spread, weights, float(ratio)


@dataclass(frozen=True, eq=False)
class Groups:
    """How a batch of filter runs forms Gaussian sums: ``runs`` mixtures of ``K``
    components each, run-major (component ``c`` of run ``r`` is entry ``r K + c``), with
    their prior weights; ``batch`` tells whether the mixtures are a batch themselves."""

    runs: int
    weights: NDArray[np.float64]
    batch: bool

    def select(
        self,
        values: NDArray,
        innovation: NDArray,
        innovation_cov: NDArray,
        log_weights: NDArray,
        threshold: float,
    ) -> tuple[NDArray, NDArray]:
        """Which samples every component of a mixture uses: those present and inside the
        gate of the mixture's predictive distribution (moment-matched with the current
        weights), the same for all its components."""
        count = self.weights.size
        present = ~np.isnan(values)
        if np.isinf(threshold):
            return present, np.zeros_like(present)
        log_w = log_weights.reshape(self.runs, count)
        w = np.exp(log_w - log_sum_exp(log_w, axis=1))[:, :, None]
        nu = np.where(present, innovation, 0.0).reshape(self.runs, count, -1)
        variance = np.diagonal(innovation_cov, axis1=-2, axis2=-1).reshape(nu.shape)
        mean = np.sum(w * nu, axis=1)
        spread = np.sum(w * (variance + (nu - mean[:, None]) ** 2), axis=1)
        outside = np.repeat(mean**2 > threshold * spread, count, axis=0)
        rejected = present & outside
        return present & ~rejected, rejected


def filter_prior(
    estimator: Callable[..., FilterResult],
    measurements: Measurements,
    scenario: Scenario,
    x0: NDArray[np.float64],
    P0: NDArray[np.float64] | None,
    components: int,
    settings: dict[str, Any],
) -> FilterResult:
    """Run ``estimator`` on the prior itself, or on its split when ``components`` > 1.

    The parameters are those of :func:`gaussian_sum`, which does the split; with one
    component the estimator runs once on ``N(x0, P0)``, with no groups.
    """
    if split(components)[0].size > 1:
        return gaussian_sum(estimator, measurements, scenario, x0, P0, components, settings)
    return estimator(measurements, scenario, x0, P0=P0, groups=None, **settings)


def gaussian_sum(
    estimator: Callable[..., FilterResult],
    measurements: Measurements,
    scenario: Scenario,
    x0: NDArray[np.float64],
    P0: NDArray[np.float64] | None,
    components: int,
    settings: dict[str, Any],
) -> FilterResult:
    """Run ``estimator`` on ``components`` components of the prior and mix them.

    Parameters
    ----------
    estimator : callable
        The single-Gaussian filter (the EKF's or the UKF's), called with ``settings`` and
        ``groups`` on a batch of runs x components.
    measurements, scenario, x0, P0
        As for the estimator.
    components : int
        ``K``.
    settings : dict
        The estimator's other keyword arguments.

    Returns
    -------
    FilterResult
        The mixture's moments, with the components' weights after every event (and the
        components' own run, if every event is stored).
    """
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    n = scenario.x0.size
    P0 = scenario.P0 if P0 is None else initial_covariance(P0, n)
    means, weights, std = split(components)
    sigma = np.sqrt(P0[SPLIT_STATE, SPLIT_STATE])
    # The prior's heading variance, minus what the components' means now carry.
    direction = P0[:, SPLIT_STATE] / P0[SPLIT_STATE, SPLIT_STATE]
    component_P0 = P0 - (1 - std**2) * P0[SPLIT_STATE, SPLIT_STATE] * np.outer(direction, direction)
    values = np.asarray(measurements.values)
    batch = values.ndim == 2
    runs = values.shape[0] if batch else 1
    starts = initial_means(x0, runs, n, batch)
    component_x0 = starts[:, None, :] + (sigma * means)[None, :, None] * direction
    stacked = Measurements(
        measurements.times,
        measurements.sensors,
        np.repeat(values.reshape(runs, -1), components, axis=0),
    )
    return estimator(
        stacked,
        scenario,
        component_x0.reshape(runs * components, -1),
        P0=symmetrize(component_P0),
        groups=Groups(runs, weights, batch),
        **settings,
    )


def merge(
    weights: NDArray, means: NDArray, covs: NDArray, angles: tuple[int, ...]
) -> tuple[NDArray, NDArray]:
    """Moment-matched mean and covariance of mixtures along axis 1.

    Parameters
    ----------
    weights : numpy.ndarray, shape (R, K, ...)
    means : numpy.ndarray, shape (R, K, ..., n)
    covs : numpy.ndarray, shape (R, K, ..., n, n)
    angles : tuple of int
        Coordinates averaged as wrapped offsets from the first component.

    Returns
    -------
    mean : numpy.ndarray, shape (R, ..., n)
    cov : numpy.ndarray, shape (R, ..., n, n)
    """
    offsets = means - means[:, :1]
    if angles:
        offsets[..., angles] = wrap(offsets[..., angles])
    mean = means[:, 0] + np.sum(weights[..., None] * offsets, axis=1)
    deviations = means - mean[:, None]
    if angles:
        deviations[..., angles] = wrap(deviations[..., angles])
    spread = deviations[..., :, None] * deviations[..., None, :]
    cov = np.sum(weights[..., None, None] * (covs + spread), axis=1)
    return mean, symmetrize(cov)
