"""Gaussian sums: a filter run on several components of the prior, weighed by the data.

When the prior is wide where the model is strongly nonlinear, one Gaussian cannot follow
the posterior. On the case study this is the heading: the vehicle starts at the origin
with ``theta = 0``, where the lidar's ``x`` and range fix the heading only to second order
(a small ``theta`` and ``-theta`` give the same readings until the vehicle turns), and a
filter linearised about a heading 10 degrees off claims information it does not have.

The Gaussian sum filter (Alspach and Sorenson 1972) writes the prior as a mixture of
narrower Gaussians, here split along the heading,

    N(x_0, P_0) ~ sum_c w_c N(x_0 + mu_c e_theta, P_0 - (sigma^2 - sigma_c^2) e_theta e_theta^T),

runs one filter per component (all of them stacked as runs of one batch, by
:func:`split_prior`), and weighs each by how well it predicted the data:
``w_c(k) ~ w_c p(z_1:k | c)``, the product of its innovations' densities
(:class:`MixtureWeights`). The gate decides for each mixture as a whole
(:class:`MixtureGate`), and the filters' recorder forms the mixtures event by event
(:class:`agv.filters.record.MixtureRecorder`). Since a component is a hypothesis about the
start, fixed in time, the filtered and smoothed densities are the mixtures of the
components' ones with these weights (the smoothed ones with the final weights). The
estimate reported is the mixture's mean and covariance (moment matching), which is what
NEES tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import count
from agv.filters.gaussian import log_sum_exp, symmetrize, wrap
from agv.filters.timeline import Event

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


def effective_size(weights: ArrayLike, axis: int = -2) -> NDArray[np.float64]:
    """How many components of Gaussian sums count: ``1 / sum_c w_c^2`` over the components'
    ``axis``, from 1 (one component carries all the weight) to ``K`` (all weigh the same).

    ``weights`` are normalised weights, for example a Gaussian-sum result's ``weights``,
    shape (..., K, J), whose components' axis is the default.
    """
    return 1.0 / np.sum(np.asarray(weights, dtype=float) ** 2, axis=axis)


@dataclass(frozen=True, eq=False)
class Mixture:
    """How a stack of filter runs forms Gaussian sums: ``runs`` mixtures of ``K``
    components each, run-major (component ``c`` of run ``r`` is entry ``r K + c``), with
    their prior weights; ``batch`` tells whether the mixtures are a batch themselves."""

    runs: int
    weights: NDArray[np.float64]
    batch: bool

    @property
    def size(self) -> int:
        """``K``, the components of each mixture."""
        return self.weights.size

    def split(self, array: NDArray) -> NDArray:
        """An array of the stacked components, (runs x K, ...), as (runs, K, ...)."""
        return array.reshape(self.runs, self.size, *array.shape[1:])


def split_prior(
    x0: NDArray[np.float64], P0: NDArray[np.float64], components: int, batch: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], Mixture]:
    """The prior ``N(x0_r, P0)`` of every run as ``components`` Gaussians split along the
    heading (see the module's docstring), stacked as runs.

    Parameters
    ----------
    x0 : numpy.ndarray, shape (R, n)
        Checked initial means.
    P0 : numpy.ndarray, shape (n, n)
        Checked initial covariance.
    components : int
        ``K``, at least 2.
    batch : bool
        Whether the runs are a batch.

    Returns
    -------
    x0 : numpy.ndarray, shape (R K, n)
        The components' means, run-major.
    P0 : numpy.ndarray, shape (n, n)
        Every component's covariance.
    mixture : Mixture
    """
    means, weights, std = split(components)
    sigma = np.sqrt(P0[SPLIT_STATE, SPLIT_STATE])
    # The prior's heading variance, minus what the components' means now carry.
    direction = P0[:, SPLIT_STATE] / P0[SPLIT_STATE, SPLIT_STATE]
    component_P0 = P0 - (1 - std**2) * P0[SPLIT_STATE, SPLIT_STATE] * np.outer(direction, direction)
    component_x0 = x0[:, None, :] + (sigma * means)[None, :, None] * direction
    runs = x0.shape[0]
    return (
        component_x0.reshape(runs * components, -1),
        symmetrize(component_P0),
        Mixture(runs, weights, batch),
    )


class MixtureWeights:
    """The components' weights of every mixture, updated event by event.

    A component is a hypothesis about the start, so its weight after the samples
    ``z_1:j`` is ``w_c p(z_1:j | c)``: ``log w_c`` plus the log-densities of its
    innovations (the updates' ``log_likelihood``), normalised.
    """

    def __init__(self, mixture: Mixture) -> None:
        self.mixture = mixture
        self.log = np.tile(np.log(mixture.weights), (mixture.runs, 1))

    def normalised(self) -> NDArray[np.float64]:
        """The weights, shape (runs, K), each mixture's summing to 1."""
        return np.exp(self.log - log_sum_exp(self.log, axis=1))

    def log_normalised(self) -> NDArray[np.float64]:
        """Their logarithms."""
        return self.log - log_sum_exp(self.log, axis=1)

    def absorb(self, log_likelihood: NDArray[np.float64]) -> None:
        """Multiply in the components' densities of an update's samples, shape (runs x K,)."""
        self.log = self.log + self.mixture.split(log_likelihood)


@dataclass(frozen=True, eq=False)
class MixtureGate:
    """The gate of Gaussian sums (:class:`agv.filters.gate.Gate`): every component of a
    mixture uses the samples present and inside the gate of the mixture's predictive
    distribution, moment-matched with the current ``weights``."""

    mixture: Mixture
    threshold: float
    weights: MixtureWeights

    def select(
        self, event: Event, values: NDArray, innovation: NDArray, innovation_cov: NDArray
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """See :meth:`agv.filters.gate.Gate.select`; ``values`` of every component."""
        present = ~np.isnan(values)
        if np.isinf(self.threshold):
            return present, np.zeros_like(present)
        w = self.weights.normalised()[:, :, None]
        nu = self.mixture.split(np.where(present, innovation, 0.0))
        variance = self.mixture.split(np.diagonal(innovation_cov, axis1=-2, axis2=-1))
        mean = np.sum(w * nu, axis=1)
        spread = np.sum(w * (variance + (nu - mean[:, None]) ** 2), axis=1)
        outside = np.repeat(mean**2 > self.threshold * spread, self.mixture.size, axis=0)
        rejected = present & outside
        return present & ~rejected, rejected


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
