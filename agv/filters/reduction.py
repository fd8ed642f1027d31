"""Keeping Gaussian sums small: pruning components whose weight has collapsed, and merging
components that have become alike.

A Gaussian sum split finely enough to follow the start (:mod:`agv.filters.mixture`) is
needed only while the data cannot yet tell its components apart; afterwards most of them
carry no weight, or have converged onto one another, and each still costs a filter. After
every grid step the sums are reduced (:func:`reduce`):

* **pruning**: a component whose normalised weight is below ``prune`` is dropped (the
  heaviest one is always kept); the weight it carried is lost, at most ``K prune`` in all;
* **merging**: while two components of a sum are closer than ``merge`` in the symmetric
  Kullback-Leibler divergence (:func:`symmetric_divergence`), the closest pair is replaced
  by the single Gaussian with the pair's weight, mean and covariance (moment matching),
  so the sum's mean and covariance are kept exactly.

The symmetric divergence measures the two components against each other, not against the
weights: two alike components are merged whatever their weights. (Runnalls' bound,
which weighs the divergence by the components' weights, merges light components into
heavy ones early; a light component is a hypothesis not yet refuted, and on the case
study merging it cost the filter its consistency.)

The reduced sums have as many components as the largest of them keeps; the others are
padded with copies of their heaviest component at weight zero, which change none of their
moments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agv.filters.gaussian import wrap
from agv.filters.mixture import merge as moments


@dataclass(frozen=True, eq=False)
class Reduction:
    """Reduced Gaussian sums, ``K'`` components each.

    Attributes
    ----------
    log_weights : numpy.ndarray, shape (R, K')
        Unnormalised; ``-inf`` in a padding slot.
    means : numpy.ndarray, shape (R, K', n)
    covs : numpy.ndarray, shape (R, K', n, n)
    source : numpy.ndarray of int, shape (R, K')
        Which of the previous components each slot continues (a merged pair: the heavier
        one; a padding slot: the heaviest component).
    """

    log_weights: NDArray[np.float64]
    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    source: NDArray[np.intp]


def symmetric_divergence(
    mean_a: NDArray, cov_a: NDArray, mean_b: NDArray, cov_b: NDArray, angles: tuple[int, ...]
) -> NDArray[np.float64]:
    """The symmetric Kullback-Leibler divergence ``KL(a || b) + KL(b || a)`` of pairs of
    Gaussians,

        (tr(P_b^-1 P_a) + tr(P_a^-1 P_b) + d^T (P_a^-1 + P_b^-1) d) / 2 - n,

    with ``d = m_a - m_b`` (angles wrapped): zero for equal Gaussians, growing with the
    squared distance of the means in either's metric.

    Parameters
    ----------
    mean_a, mean_b : numpy.ndarray, shape (P, n)
    cov_a, cov_b : numpy.ndarray, shape (P, n, n)
    angles : tuple of int
        The coordinates that are angles.

    Returns
    -------
    numpy.ndarray, shape (P,)
    """
    d = mean_a - mean_b
    if angles:
        d[:, angles] = wrap(d[:, angles])
    inv_a, inv_b = np.linalg.inv(cov_a), np.linalg.inv(cov_b)
    quadratic = np.einsum("pi,pij,pj->p", d, inv_a + inv_b, d)
    traces = np.einsum("pij,pji->p", inv_b, cov_a) + np.einsum("pij,pji->p", inv_a, cov_b)
    return 0.5 * (quadratic + traces) - mean_a.shape[1]


def reduce(
    log_weights: NDArray[np.float64],
    means: NDArray[np.float64],
    covs: NDArray[np.float64],
    *,
    prune: float | None,
    merge: float | None,
    angles: tuple[int, ...] = (),
) -> Reduction:
    """Prune and merge every Gaussian sum (see the module's docstring).

    Parameters
    ----------
    log_weights : numpy.ndarray, shape (R, K)
        The components' log-weights, unnormalised; ``-inf`` for a padding slot, which is
        dropped.
    means : numpy.ndarray, shape (R, K, n)
    covs : numpy.ndarray, shape (R, K, n, n)
    prune : float or None
        Drop the components of normalised weight below this (None: none).
    merge : float or None
        Merge pairs closer than this symmetric divergence (None: none).
    angles : tuple of int
        The coordinates that are angles.

    Returns
    -------
    Reduction
    """
    runs = log_weights.shape[0]
    log_weights = log_weights.copy()
    means, covs = means.copy(), covs.copy()
    heaviest = np.argmax(log_weights, axis=1)
    keep = np.isfinite(log_weights)
    if prune is not None:
        top = log_weights[np.arange(runs), heaviest][:, None]
        share = np.exp(log_weights - top)
        keep &= share >= prune * share.sum(axis=1, keepdims=True)
    keep[np.arange(runs), heaviest] = True
    if merge is not None:
        for run in np.flatnonzero(keep.sum(axis=1) > 1):
            _merge_closest(log_weights[run], means[run], covs[run], keep[run], merge, angles)
    kept = keep.sum(axis=1)
    size = int(kept.max())
    order = np.argsort(~keep, axis=1, kind="stable")[:, :size]  # the kept ones, in order
    filled = np.arange(size)[None, :] < kept[:, None]
    source = np.where(filled, order, heaviest[:, None])
    return Reduction(
        log_weights=np.where(filled, np.take_along_axis(log_weights, source, axis=1), -np.inf),
        means=np.take_along_axis(means, source[:, :, None], axis=1),
        covs=np.take_along_axis(covs, source[:, :, None, None], axis=1),
        source=source,
    )


def _merge_closest(
    log_weights: NDArray,
    means: NDArray,
    covs: NDArray,
    keep: NDArray,
    threshold: float,
    angles: tuple[int, ...],
) -> None:
    """Merge the closest pair of one sum's kept components while it is closer than
    ``threshold``; in place (the heavier of a pair holds the merged one)."""
    rows = np.flatnonzero(keep)
    while rows.size > 1:
        first, second = np.triu_indices(rows.size, 1)
        a, b = rows[first], rows[second]
        divergence = symmetric_divergence(means[a], covs[a], means[b], covs[b], angles)
        closest = int(np.argmin(divergence))
        if divergence[closest] >= threshold:
            return
        pair = np.array([a[closest], b[closest]])
        if log_weights[pair[1]] > log_weights[pair[0]]:
            pair = pair[::-1]
        weights = np.exp(log_weights[pair] - log_weights[pair].max())
        mean, cov = moments(
            (weights / weights.sum())[None], means[pair][None], covs[pair][None], angles
        )
        survivor, absorbed = pair
        means[survivor], covs[survivor] = mean[0], cov[0]
        if angles:
            means[survivor, list(angles)] = wrap(means[survivor, list(angles)])
        log_weights[survivor] = np.logaddexp(log_weights[survivor], log_weights[absorbed])
        keep[absorbed] = False
        rows = rows[rows != absorbed]
