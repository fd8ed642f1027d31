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
#: The state of the second, lateral split (:func:`split_prior`'s ``lateral``): ``y``.
LATERAL_STATE = 1
#: The lateral components' standard deviation on ``y``, as a fraction of the prior's.
LATERAL_RATIO = 0.5
#: The lateral components' means span this many standard deviations on each side.
LATERAL_SPAN = 1.5


def split(
    components: int, ratio: float = COMPONENT_RATIO, span: float = SPAN
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """A standard normal as a sum of ``components`` narrower Gaussians.

    The means are equally spaced over ``+/- span`` standard deviations of the means'
    spread, the weights are the Gaussian density there (normalised), and the spread is
    scaled so that the mixture has exactly mean 0 and variance 1.

    Parameters
    ----------
    components : int
        ``K``, at least 1 (1 returns the Gaussian itself).
    ratio : float
        Each component's standard deviation, in (0, 1).
    span : float
        Where the outermost means lie, in standard deviations of the means' spread (> 0).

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
    if not span > 0:
        raise ValueError(f"span must be positive, got {span}")
    if components == 1:
        return np.zeros(1), np.ones(1), 1.0
    grid = np.linspace(-span, span, components)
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
    x0: NDArray[np.float64],
    P0: NDArray[np.float64],
    components: int,
    batch: bool,
    lateral: int = 1,
) -> tuple[NDArray[np.float64], NDArray[np.float64], Mixture]:
    """The prior ``N(x0_r, P0)`` of every run as Gaussians split along the heading (see the
    module's docstring) and, with ``lateral > 1``, each of them along ``y`` as well, stacked
    as runs.

    The second split is the first one's construction applied to a heading component's
    covariance, along ``y`` (:data:`LATERAL_STATE`, ratio :data:`LATERAL_RATIO`, means over
    ``+/-`` :data:`LATERAL_SPAN`): away from the symmetry point the lidar's range sees ``y``
    through ``y^2`` and cannot tell its sign until the vehicle has moved sideways, the same
    ambiguity the heading split answers for ``theta``. Each split keeps the mean and the
    covariance exactly, so their product does too.

    Parameters
    ----------
    x0 : numpy.ndarray, shape (R, n)
        Checked initial means.
    P0 : numpy.ndarray, shape (n, n)
        Checked initial covariance.
    components : int
        Components along the heading, at least 1.
    batch : bool
        Whether the runs are a batch.
    lateral : int
        Components along ``y`` of each, at least 1; ``K = components * lateral``.

    Returns
    -------
    x0 : numpy.ndarray, shape (R K, n)
        The components' means, run-major (the lateral index the faster).
    P0 : numpy.ndarray, shape (n, n)
        Every component's covariance.
    mixture : Mixture
    """
    heading, heading_weights, heading_P0 = _split_along(P0, SPLIT_STATE, split(components))
    sideways, sideways_weights, component_P0 = _split_along(
        heading_P0, LATERAL_STATE, split(lateral, LATERAL_RATIO, LATERAL_SPAN)
    )
    offsets = (heading[:, None, :] + sideways[None, :, :]).reshape(-1, P0.shape[0])
    weights = np.outer(heading_weights, sideways_weights).ravel()
    runs = x0.shape[0]
    component_x0 = x0[:, None, :] + offsets[None]
    return (
        component_x0.reshape(runs * weights.size, -1),
        symmetrize(component_P0),
        Mixture(runs, weights, batch),
    )


def _split_along(
    P0: NDArray[np.float64], state: int, standard: tuple[NDArray, NDArray, float]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``N(0, P0)`` split along ``state`` by the standard normal's ``split`` ``standard``:
    the components' mean offsets (K, n), their weights (K,) and their covariance (n, n).

    The offsets move along ``P0[:, state] / P0[state, state]``, the direction in which the
    other states follow ``state``; the covariance loses what the offsets' spread now
    carries."""
    means, weights, std = standard
    variance = P0[state, state]
    direction = P0[:, state] / variance
    offsets = (np.sqrt(variance) * means)[:, None] * direction
    cov = P0 - (1 - std**2) * variance * np.outer(direction, direction)
    return offsets, weights, cov


class MixtureWeights:
    """The components' weights of every mixture, updated event by event.

    A component is a hypothesis about the start, so its weight after the samples
    ``z_1:j`` is ``w_c p(z_1:j | c)``: ``log w_c`` plus the log-densities of its
    innovations (the updates' ``log_likelihood``), normalised. A reduction of the mixtures
    (:mod:`agv.filters.reduction`) replaces ``log`` with that of the components it keeps;
    the current number of components per mixture is ``log.shape[1]``.
    """

    def __init__(self, mixture: Mixture) -> None:
        self.mixture = mixture
        self.log = np.tile(np.log(mixture.weights), (mixture.runs, 1))

    def split(self, array: NDArray) -> NDArray:
        """An array of the stacked components, (runs x K, ...), as (runs, K, ...), for the
        current ``K``."""
        return array.reshape(*self.log.shape, *array.shape[1:])

    def normalised(self) -> NDArray[np.float64]:
        """The weights, shape (runs, K), each mixture's summing to 1."""
        return np.exp(self.log - log_sum_exp(self.log, axis=1))

    def log_normalised(self) -> NDArray[np.float64]:
        """Their logarithms."""
        return self.log - log_sum_exp(self.log, axis=1)

    def absorb(self, log_likelihood: NDArray[np.float64]) -> None:
        """Multiply in the components' densities of an update's samples, shape (runs x K,)."""
        self.log = self.log + self.split(log_likelihood)


def clutter_log_likelihood(
    rejected: NDArray[np.bool_], sensors: tuple[str, ...], log_density: dict[str, float]
) -> NDArray[np.float64]:
    """What the rejected samples of an update tell about a component: the log-density of
    the clutter that a rejected sample is taken to be, summed over the rejected samples.

    A component that rejects a sample explains it as an outlier, whose density (the outlier
    rate spread over the sensor's range) is far below that of a sample a component
    predicts; without this term a component would lose nothing by rejecting what it cannot
    explain, and a wrong component could outweigh the right one by refusing the data that
    contradict it.

    Parameters
    ----------
    rejected : numpy.ndarray of bool, shape (R, k)
        The update's rejected samples (:class:`agv.filters.gate.Gate`).
    sensors : tuple of str
        The event's sensors, one per column.
    log_density : dict of str to float
        Each sensor's log clutter density.

    Returns
    -------
    numpy.ndarray, shape (R,)
    """
    densities = np.array([log_density[name] for name in sensors])
    return rejected @ densities


@dataclass(frozen=True, eq=False)
class MixtureGate:
    """The gate of Gaussian sums (:class:`agv.filters.gate.Gate`): every component of a
    mixture uses the samples present and inside the gate of the mixture's predictive
    distribution, moment-matched with the current ``weights``."""

    threshold: float
    weights: MixtureWeights

    def select(
        self, event: Event, values: NDArray, innovation: NDArray, innovation_cov: NDArray
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """See :meth:`agv.filters.gate.Gate.select`; ``values`` of every component."""
        present = ~np.isnan(values)
        if np.isinf(self.threshold):
            return present, np.zeros_like(present)
        split = self.weights.split
        w = self.weights.normalised()[:, :, None]
        nu = split(np.where(present, innovation, 0.0))
        variance = split(np.diagonal(innovation_cov, axis1=-2, axis2=-1))
        mean = np.sum(w * nu, axis=1)
        spread = np.sum(w * (variance + (nu - mean[:, None]) ** 2), axis=1)
        outside = np.repeat(mean**2 > self.threshold * spread, w.shape[1], axis=0)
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
