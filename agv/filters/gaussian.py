"""The linear-Gaussian algebra the filters share, on stacks of runs.

Every function takes arrays with a leading runs axis ``R``: means ``(R, n)``, covariances
``(R, n, n)``, stacked measurements ``(R, k)``. Inverses are never formed: gains come from
:func:`numpy.linalg.solve`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray


def wrap(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles brought into ``[-pi, pi]`` by whole turns (the nearest one)."""
    return angle - _TURN * np.round(angle / _TURN)


_TURN = 2 * np.pi


def log_sum_exp(values: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    """``log(sum(exp(values)))`` along ``axis`` (kept), without overflow."""
    largest = np.max(values, axis=axis, keepdims=True)
    return largest + np.log(np.sum(np.exp(values - largest), axis=axis, keepdims=True))


def wrap_columns(values: NDArray[np.float64], columns: tuple[int, ...]) -> NDArray[np.float64]:
    """``values`` with the given last-axis columns wrapped (a copy if any is)."""
    if not columns:
        return values
    values = values.copy()
    values[..., columns] = wrap(values[..., columns])
    return values


def symmetrize(cov: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(P + P^T) / 2``: removes the round-off asymmetry of a covariance update."""
    return 0.5 * (cov + np.swapaxes(cov, -1, -2))


@dataclass(frozen=True, eq=False)
class Correction:
    """The outcome of one stacked update of every run.

    Attributes
    ----------
    mean : numpy.ndarray, shape (R, n)
    cov : numpy.ndarray, shape (R, n, n)
    innovation : numpy.ndarray, shape (R, k)
        NaN where a sample was not used.
    innovation_cov : numpy.ndarray, shape (R, k, k)
    used, rejected : numpy.ndarray of bool, shape (R, k)
    nis : numpy.ndarray, shape (R,)
    log_likelihood : numpy.ndarray, shape (R,)
        ``log N(z~; 0, S)`` over the samples used: the predictive density of the
        measurements, which weighs the components of a Gaussian sum.
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    innovation: NDArray[np.float64]
    innovation_cov: NDArray[np.float64]
    used: NDArray[np.bool_]
    rejected: NDArray[np.bool_]
    nis: NDArray[np.float64]
    log_likelihood: NDArray[np.float64]


def correct(
    mean: NDArray[np.float64],
    cov: NDArray[np.float64],
    innovation: NDArray[np.float64],
    cross_cov: NDArray[np.float64],
    innovation_cov: NDArray[np.float64],
    variances: NDArray[np.float64],
    used: NDArray[np.bool_],
    rejected: NDArray[np.bool_],
    joseph_H: NDArray[np.float64] | None = None,
) -> Correction:
    """The Kalman update ``m + K z~`` with ``K = C S^-1``, of every run.

    Samples that are not ``used`` are taken out exactly: their innovation is set to zero,
    their column of ``C`` and their off-diagonal entries of ``S`` too (as a zero row of
    ``H`` would do), so that they change nothing, and a run's update has the size of the
    samples it has.

    Parameters
    ----------
    mean, cov : numpy.ndarray, shapes (R, n), (R, n, n)
        Predicted moments.
    innovation : numpy.ndarray, shape (R, k)
        ``z - z_hat``, angles already wrapped; anything where unused.
    cross_cov : numpy.ndarray, shape (R, n, k)
        ``C = Cov(x, z)``; ``P H^T`` for the EKF.
    innovation_cov : numpy.ndarray, shape (R, k, k)
        ``S``, including the measurement noise.
    variances : numpy.ndarray, shape (k,)
        The measurement-noise variances (``R`` is diagonal).
    used, rejected : numpy.ndarray of bool, shape (R, k)
        From the update's gate (:mod:`agv.filters.gate`).
    joseph_H : numpy.ndarray, shape (R, k, n), optional
        The EKF's ``H``: the covariance is then updated in Joseph form,
        ``(I - K H) P (I - K H)^T + K R K^T``, positive semi-definite for any gain in exact
        arithmetic and far more robust to round-off than ``P - K S K^T`` (which the UKF,
        without ``H``, uses); in floating point it can still lose definiteness when ``P`` is
        nearly singular.

    Returns
    -------
    Correction
    """
    if not used.all():
        both = used[:, :, None] & used[:, None, :]
        innovation = np.where(used, innovation, 0.0)
        cross_cov = cross_cov * used[:, None, :]
        innovation_cov = np.where(both, innovation_cov, 0.0) + np.where(used, 0.0, variances)[
            :, :, None
        ] * np.eye(variances.size)
        if joseph_H is not None:
            joseph_H = joseph_H * used[:, :, None]
    # One solve gives K^T = S^-1 C^T and S^-1 z~.
    right = np.concatenate([np.swapaxes(cross_cov, 1, 2), innovation[:, :, None]], axis=2)
    solved = np.linalg.solve(innovation_cov, right)
    gain_t = solved[:, :, :-1]
    gain = np.swapaxes(gain_t, 1, 2)
    updated_mean = mean + (gain @ innovation[:, :, None])[:, :, 0]
    if joseph_H is None:
        updated_cov = cov - gain @ (innovation_cov @ gain_t)
    else:
        keep = _identity(mean.shape[1]) - gain @ joseph_H
        updated_cov = keep @ cov @ np.swapaxes(keep, 1, 2) + (gain * variances) @ gain_t
    nis = (innovation[:, None, :] @ solved[:, :, -1:])[:, 0, 0]
    # The unused rows of S hold their variance alone: take them out of the determinant.
    _, log_det = np.linalg.slogdet(innovation_cov)
    log_det = log_det - np.sum(np.where(used, 0.0, np.log(variances)), axis=1)
    log_likelihood = -0.5 * (nis + log_det + used.sum(axis=1) * np.log(2 * np.pi))
    return Correction(
        mean=updated_mean,
        cov=symmetrize(updated_cov),
        innovation=np.where(used, innovation, np.nan),
        innovation_cov=innovation_cov,
        used=used,
        rejected=rejected,
        nis=nis,
        log_likelihood=log_likelihood,
    )


@cache
def _identity(size: int) -> NDArray[np.float64]:
    identity = np.eye(size)
    identity.setflags(write=False)
    return identity


def square_root(cov: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """A square root ``L L^T = P`` of every covariance: Cholesky, else eigen.

    When a covariance has lost its positive definiteness to round-off, its Cholesky
    factorisation fails; the fallback is the symmetric eigen-decomposition
    ``V diag(sqrt(max(lambda, 0)))``, which sets the (tiny) negative eigenvalues to zero.
    Which runs needed it is returned, so that it is counted, not hidden.

    Returns
    -------
    root : numpy.ndarray, shape (R, n, n)
    fallback : numpy.ndarray of bool, shape (R,)
    """
    try:
        return np.linalg.cholesky(cov), np.zeros(cov.shape[0], dtype=bool)
    except np.linalg.LinAlgError:
        pass
    roots = np.empty_like(cov)
    fallback = np.zeros(cov.shape[0], dtype=bool)
    for r, matrix in enumerate(cov):
        try:
            roots[r] = np.linalg.cholesky(matrix)
        except np.linalg.LinAlgError:
            eigenvalues, eigenvectors = np.linalg.eigh(matrix)
            roots[r] = eigenvectors * np.sqrt(np.clip(eigenvalues, 0.0, None))
            fallback[r] = True
    return roots, fallback
