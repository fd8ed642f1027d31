"""The weights and sigma points of the scaled unscented transform.

The scaled unscented transform (Wan and van der Merwe 2000; Julier and Uhlmann 2004)
represents a Gaussian of dimension ``n`` by ``2 n + 1`` sigma points, the mean and the mean
plus and minus the columns of a square root of the covariance scaled by
``sqrt(n + lambda)``, with

* ``lambda = alpha^2 (n + kappa) - n``;
* mean weights ``Wm0 = lambda / (n + lambda)`` and ``Wm_i = 1 / (2 (n + lambda))``;
* covariance weights ``Wc0 = Wm0 + 1 - alpha^2 + beta`` and ``Wc_i = Wm_i``.

This is ``form="standard"``, also what the report's listing ``UKF_progetto.m`` computes
(lines 69-74). The report's text prints two of the formulas differently,
``lambda = alpha^2 (n + kappa) + n`` and ``Wc0 = Wm0 + 1 + alpha^2 + beta``;
``form="report-text"`` evaluates them, so that the book can show what they would do.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import positive_integer

Form = Literal["standard", "report-text"]
_FORMS = ("standard", "report-text")


@dataclass(frozen=True)
class UnscentedWeights:
    """The parameters and weights of one unscented transform.

    Attributes
    ----------
    n : int
        Dimension of the transformed variable.
    lam : float
        The scaling ``lambda``.
    spread : float
        ``sqrt(n + lambda)``, the factor on the covariance's square root.
    mean : numpy.ndarray, shape (2 n + 1,)
        Weights of the sigma points in the mean, the central point first.
    covariance : numpy.ndarray, shape (2 n + 1,)
        Weights in the covariance.
    """

    n: int
    lam: float
    spread: float
    mean: NDArray[np.float64]
    covariance: NDArray[np.float64]


def unscented_weights(
    n: int,
    alpha: float = 1.0,
    beta: float = 2.0,
    kappa: float = 0.0,
    *,
    form: Form = "standard",
) -> UnscentedWeights:
    """The weights of the scaled unscented transform.

    Parameters
    ----------
    n : int
        Dimension of the transformed variable (8 for the report's augmented state).
    alpha, beta, kappa : float
        Spread, prior-knowledge and secondary scaling parameters; the defaults are the
        report's.
    form : {"standard", "report-text"}
        ``"standard"``: the formulas of the literature and of the report's listing;
        ``"report-text"``: the two formulas as the report's text prints them.

    Returns
    -------
    UnscentedWeights

    Raises
    ------
    ValueError
        If ``n`` is not a positive integer, ``form`` is unknown, or ``n + lambda <= 0``.
    """
    positive_integer(n, "n")
    if form not in _FORMS:
        raise ValueError(f"form must be one of {_FORMS}, got {form!r}")
    sign = -1.0 if form == "standard" else 1.0
    lam = alpha**2 * (n + kappa) + sign * n
    if n + lam <= 0:
        raise ValueError(f"n + lambda must be positive, got {n + lam}")
    mean = np.full(2 * n + 1, 1.0 / (2 * (n + lam)))
    mean[0] = lam / (n + lam)
    covariance = mean.copy()
    covariance[0] = mean[0] + 1.0 + sign * alpha**2 + beta
    return UnscentedWeights(
        n=int(n), lam=float(lam), spread=float(np.sqrt(n + lam)), mean=mean, covariance=covariance
    )


def sigma_offsets(root: NDArray[np.float64], weights: UnscentedWeights) -> NDArray[np.float64]:
    """The sigma points' offsets from the mean: 0, then plus and minus the columns of the
    square root ``root`` scaled by ``sqrt(n + lambda)``.

    Parameters
    ----------
    root : numpy.ndarray, shape (..., n, n)
        A square root ``L L^T = P`` of the covariance (a Cholesky factor, or another).
    weights : UnscentedWeights

    Returns
    -------
    numpy.ndarray, shape (..., 2 n + 1, n)
    """
    n = root.shape[-1]
    offsets = np.zeros((*root.shape[:-2], 2 * n + 1, n))
    offsets[..., 1 : n + 1, :] = weights.spread * np.swapaxes(root, -1, -2)
    offsets[..., n + 1 :, :] = -offsets[..., 1 : n + 1, :]
    return offsets


def sigma_points(mean: ArrayLike, cov: ArrayLike, weights: UnscentedWeights) -> NDArray[np.float64]:
    """The ``2 n + 1`` sigma points of a Gaussian (or of a stack of them), shape
    (..., 2 n + 1, n): the mean plus :func:`sigma_offsets`.

    The square root of ``cov`` is its Cholesky factor; any square root gives the same
    mean and covariance of a linear map, and the report uses one from the SVD.
    """
    mean = np.asarray(mean, dtype=float)
    root = np.linalg.cholesky(np.asarray(cov, dtype=float))
    if mean.shape[-1:] != (weights.n,):
        raise ValueError(f"mean must have shape (..., {weights.n}), got {mean.shape}")
    return mean[..., None, :] + sigma_offsets(root, weights)


def unscented_transform(
    mean: ArrayLike,
    cov: ArrayLike,
    function: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    weights: UnscentedWeights,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean and covariance of ``function(X)`` for ``X ~ N(mean, cov)``, by sigma points.

    Parameters
    ----------
    mean : array_like, shape (n,)
    cov : array_like, shape (n, n)
    function : callable
        Maps points of shape (k, n) to shape (k, m), row by row.
    weights : UnscentedWeights

    Returns
    -------
    mean : numpy.ndarray, shape (m,)
    cov : numpy.ndarray, shape (m, m)
    """
    images = np.asarray(function(sigma_points(mean, cov, weights)), dtype=float)
    image_mean = weights.mean @ images
    deviations = images - image_mean
    return image_mean, (weights.covariance[:, None] * deviations).T @ deviations
