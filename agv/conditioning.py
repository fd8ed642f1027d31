"""Gaussian beliefs and their conditioning: the one step every Kalman filter repeats.

If a vector is Gaussian, any part of it given the rest is Gaussian too, with

    mean = m_a + P_ab P_bb^-1 (b - m_b),    cov = P_aa - P_ab P_bb^-1 P_ba,

the covariance being the Schur complement of ``P_bb`` in the joint covariance
(:func:`condition`). A measurement ``z = h(x) + v`` makes ``(x, z)`` one vector; when
``h`` is linear that vector is Gaussian and conditioning it on ``z`` is the Kalman update
(:func:`linear_joint`). When ``h`` is not linear the joint is not Gaussian, and the
extended and unscented filters replace it by a Gaussian with approximately its first two
moments, by linearising ``h`` at the mean (:func:`linearised_joint`) or from sigma points
(:func:`unscented_joint`), before conditioning it the same way. For a scalar state,
:func:`grid_posterior` computes the exact posterior density by Bayes' rule on a grid, to
compare, and :func:`grid_divergence` how far a Gaussian is from it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import cho_factor, cho_solve

from agv.unscented import UnscentedWeights, sigma_points, unscented_weights

__all__ = [
    "condition",
    "gaussian_density",
    "grid_divergence",
    "grid_posterior",
    "linear_joint",
    "linearised_joint",
    "unscented_joint",
]

Moments = tuple[NDArray[np.float64], NDArray[np.float64]]


def _moments(mean: ArrayLike, cov: ArrayLike) -> Moments:
    """``mean`` (n,) and ``cov`` (n, n) as float arrays; ValueError naming a bad one."""
    mean = np.atleast_1d(np.asarray(mean, dtype=float))
    cov = np.atleast_2d(np.asarray(cov, dtype=float))
    if mean.ndim != 1:
        raise ValueError(f"mean must be a vector, got shape {mean.shape}")
    if cov.shape != (mean.size, mean.size):
        raise ValueError(f"cov must have shape ({mean.size}, {mean.size}), got {cov.shape}")
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
        raise ValueError("mean and cov must be finite")
    if not np.allclose(cov, cov.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(cov).max())):
        raise ValueError("cov must be symmetric")
    return mean, cov


def condition(mean: ArrayLike, cov: ArrayLike, observed: ArrayLike, value: ArrayLike) -> Moments:
    """The Gaussian of the unobserved components of a Gaussian vector given the others.

    With the components split into the unobserved ``a`` and the observed ``b``,

        mean_a|b = m_a + P_ab P_bb^-1 (value - m_b),
        P_a|b = P_aa - P_ab P_bb^-1 P_ba    (the Schur complement of P_bb).

    Parameters
    ----------
    mean : array_like, shape (n,)
    cov : array_like, shape (n, n)
        Symmetric; its observed block ``P_bb`` must be positive definite.
    observed : array_like of int
        Indices of the observed components, distinct, in the order of ``value``.
    value : array_like, shape (len(observed),)
        Their observed values.

    Returns
    -------
    mean : numpy.ndarray, shape (n - len(observed),)
    cov : numpy.ndarray, shape (n - len(observed), n - len(observed))
        Of the unobserved components, in their original order.

    Raises
    ------
    ValueError
        If the shapes do not match, an index is repeated or out of range, or ``P_bb`` is
        not positive definite.
    """
    mean, cov = _moments(mean, cov)
    observed = np.atleast_1d(np.asarray(observed))
    if observed.ndim != 1 or not np.issubdtype(observed.dtype, np.integer):
        raise ValueError("observed must be a 1-D array of integer indices")
    if np.unique(observed).size != observed.size:
        raise ValueError("observed must not repeat an index")
    if observed.size and (observed.min() < 0 or observed.max() >= mean.size):
        raise ValueError(f"observed must index the {mean.size} components")
    value = np.atleast_1d(np.asarray(value, dtype=float))
    if value.shape != observed.shape:
        raise ValueError(f"value must have shape {observed.shape}, got {value.shape}")
    rest = np.setdiff1d(np.arange(mean.size), observed)
    if observed.size == 0:
        return mean[rest], cov[np.ix_(rest, rest)]
    try:
        factor = cho_factor(cov[np.ix_(observed, observed)])
    except np.linalg.LinAlgError:
        raise ValueError("the observed block of cov must be positive definite") from None
    cross = cov[np.ix_(rest, observed)]
    gain = cho_solve(factor, cross.T).T  # P_ab P_bb^-1, without forming the inverse
    posterior_mean = mean[rest] + gain @ (value - mean[observed])
    posterior_cov = cov[np.ix_(rest, rest)] - gain @ cross.T
    return posterior_mean, 0.5 * (posterior_cov + posterior_cov.T)


def _noise(R: ArrayLike, size: int) -> NDArray[np.float64]:
    R = np.atleast_2d(np.asarray(R, dtype=float))
    if R.shape != (size, size):
        raise ValueError(f"R must have shape ({size}, {size}), got {R.shape}")
    return R


def linear_joint(
    mean: ArrayLike, cov: ArrayLike, H: ArrayLike, R: ArrayLike, offset: ArrayLike = 0.0
) -> Moments:
    """The joint Gaussian of ``(x, z)`` for ``x ~ N(mean, cov)`` and ``z = H x + offset + v``.

    With ``v ~ N(0, R)`` independent of ``x``: mean ``(m, H m + offset)`` and covariance
    ``[[P, P H^T], [H P, H P H^T + R]]``. Conditioning it on ``z``
    (:func:`condition` with ``observed = n, ..., n + m - 1``) is the Kalman update.

    Parameters
    ----------
    mean : array_like, shape (n,)
    cov : array_like, shape (n, n)
    H : array_like, shape (m, n)
    R : array_like, shape (m, m)
    offset : array_like, shape (m,) or scalar

    Returns
    -------
    mean : numpy.ndarray, shape (n + m,)
    cov : numpy.ndarray, shape (n + m, n + m)
    """
    mean, cov = _moments(mean, cov)
    H = np.atleast_2d(np.asarray(H, dtype=float))
    if H.shape[1] != mean.size:
        raise ValueError(f"H must have {mean.size} columns, got shape {H.shape}")
    R = _noise(R, H.shape[0])
    cross = cov @ H.T
    joint_mean = np.concatenate([mean, H @ mean + offset])
    joint_cov = np.block([[cov, cross], [cross.T, H @ cross + R]])
    return joint_mean, joint_cov


def linearised_joint(
    mean: ArrayLike,
    cov: ArrayLike,
    h: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    jacobian: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    R: ArrayLike,
) -> Moments:
    """The extended Kalman filter's Gaussian for ``(x, z)``, ``z = h(x) + v``.

    ``h`` is replaced by its tangent at the mean, ``h(m) + H (x - m)`` with
    ``H = jacobian(m)``, and the joint of that linear map is :func:`linear_joint`.

    Parameters
    ----------
    mean, cov : the Gaussian of ``x``
    h : callable
        Maps states of shape (k, n) to measurements of shape (k, m), row by row.
    jacobian : callable
        Maps states of shape (k, n) to ``dh/dx`` at each, shape (k, m, n).
    R : array_like, shape (m, m)
        Covariance of ``v``.
    """
    mean, cov = _moments(mean, cov)
    H = np.asarray(jacobian(mean[None, :]), dtype=float)[0]
    offset = np.asarray(h(mean[None, :]), dtype=float)[0] - H @ mean
    return linear_joint(mean, cov, H, R, offset)


def unscented_joint(
    mean: ArrayLike,
    cov: ArrayLike,
    h: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    R: ArrayLike,
    weights: UnscentedWeights | None = None,
) -> Moments:
    """The unscented Kalman filter's Gaussian for ``(x, z)``, ``z = h(x) + v``.

    The moments of ``(x, h(x))`` are the weighted moments of the sigma points of ``x``
    and their images (:mod:`agv.unscented`), and ``R`` is added to the block of ``z``.

    Parameters
    ----------
    mean, cov : the Gaussian of ``x``
    h : callable
        Maps points of shape (k, n) to measurements of shape (k, m), row by row.
    R : array_like, shape (m, m)
    weights : UnscentedWeights, optional
        The transform's weights; by default those of :func:`agv.unscented.unscented_weights`
        for ``n``, with the report's parameters.
    """
    mean, cov = _moments(mean, cov)
    weights = unscented_weights(mean.size) if weights is None else weights
    points = sigma_points(mean, cov, weights)
    images = np.asarray(h(points), dtype=float).reshape(points.shape[0], -1)
    stacked = np.concatenate([points, images], axis=1)
    joint_mean = weights.mean @ stacked
    deviations = stacked - joint_mean
    joint_cov = (weights.covariance[:, None] * deviations).T @ deviations
    m = images.shape[1]
    joint_cov[-m:, -m:] += _noise(R, m)
    return joint_mean, 0.5 * (joint_cov + joint_cov.T)


def gaussian_density(x: ArrayLike, mean: float, variance: float) -> NDArray[np.float64]:
    """The density of ``N(mean, variance)`` at ``x``."""
    x = np.asarray(x, dtype=float)
    return np.exp(-0.5 * (x - mean) ** 2 / variance) / np.sqrt(2 * np.pi * variance)


def grid_posterior(
    grid: ArrayLike,
    prior_mean: float,
    prior_variance: float,
    h: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    noise_variance: float,
    z: float,
) -> NDArray[np.float64]:
    """The exact posterior density of a scalar ``x`` given ``z = h(x) + v``, on a grid.

    Bayes' rule, ``p(x | z) = p(z | x) p(x) / p(z)``, evaluated at every grid point with
    the prior ``N(prior_mean, prior_variance)`` and ``v ~ N(0, noise_variance)``, and
    normalised by the trapezoidal rule over the grid (which must cover the posterior).

    Parameters
    ----------
    grid : array_like, shape (k,)
        Increasing values of ``x``.
    h : callable
        Maps states of shape (k, 1) to noiseless measurements of shape (k, 1), row by
        row, as for :func:`unscented_joint`.

    Returns
    -------
    numpy.ndarray, shape (k,)
    """
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size < 3 or np.any(np.diff(grid) <= 0):
        raise ValueError("grid must be a 1-D increasing array of at least 3 points")
    for name, variance in (("prior_variance", prior_variance), ("noise_variance", noise_variance)):
        if not variance > 0:
            raise ValueError(f"{name} must be positive, got {variance}")
    log_density = (
        -0.5 * (grid - prior_mean) ** 2 / prior_variance
        - 0.5
        * (z - np.asarray(h(grid[:, None]), dtype=float).reshape(grid.size)) ** 2
        / noise_variance
    )
    density = np.exp(log_density - log_density.max())
    return density / np.trapezoid(density, grid)


def grid_divergence(grid: ArrayLike, density: ArrayLike, mean: float, variance: float) -> float:
    """The Kullback-Leibler divergence of ``N(mean, variance)`` from a density on a grid.

    ``KL(p || q) = integral of p log(p / q)``, with ``p`` the density given at the grid
    points (as :func:`grid_posterior` returns it) and ``q`` the Gaussian, by the
    trapezoidal rule; points where ``p`` is zero add nothing. It is zero only when the two
    agree, and among Gaussians ``q`` it is smallest for the one with ``p``'s own mean and
    variance.

    Parameters
    ----------
    grid : array_like, shape (k,)
        Increasing values of ``x`` that cover ``p``.
    density : array_like, shape (k,)
        Non-negative values of ``p`` at ``grid``, integrating to one over it.
    mean, variance : float
        Of the Gaussian ``q``; ``variance`` positive.

    Returns
    -------
    float
        In nats.
    """
    grid = np.asarray(grid, dtype=float)
    density = np.asarray(density, dtype=float)
    if grid.ndim != 1 or grid.size < 3 or np.any(np.diff(grid) <= 0):
        raise ValueError("grid must be a 1-D increasing array of at least 3 points")
    if density.shape != grid.shape or np.any(density < 0):
        raise ValueError("density must be non-negative, with one value per grid point")
    if not variance > 0:
        raise ValueError(f"variance must be positive, got {variance}")
    log_q = -0.5 * (grid - mean) ** 2 / variance - 0.5 * np.log(2 * np.pi * variance)
    positive = density > 0
    integrand = np.zeros_like(grid)
    integrand[positive] = density[positive] * (np.log(density[positive]) - log_q[positive])
    return float(np.trapezoid(integrand, grid))
