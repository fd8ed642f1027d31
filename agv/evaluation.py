"""How good an estimate is: errors against the truth, RMSE, NEES, NIS, settling times.

Every function works on arrays with any leading axes (runs of a batch, configurations):
states ``(..., K, 6)`` on the scenario's grid, as :class:`agv.simulation.Run` and the
filters' results give them, so that an error is ``estimate - truth`` with no interpolation.
The two angles (heading and steering) are compared on the circle: their errors are
wrapped into ``[-pi, pi]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from agv.filters.gaussian import wrap
from agv.filters.result import FilterResult, SmootherResult

#: Indices of the states that are angles: theta and psi.
ANGLE_STATES = (2, 3)


def _states(value: ArrayLike, name: str) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.ndim < 2 or array.shape[-1] != 6:
        raise ValueError(f"{name} must have shape (..., K, 6), got {array.shape}")
    return array


def errors(estimate: ArrayLike, truth: ArrayLike) -> NDArray[np.float64]:
    """``estimate - truth`` with the angle errors wrapped, shape (..., K, 6).

    Parameters
    ----------
    estimate : array_like, shape (..., K, 6)
        Estimated states on the grid (a result's ``x``).
    truth : array_like, shape (..., K, 6)
        True states on the same grid (a run's ``x``); broadcast against ``estimate``.
    """
    estimate = _states(estimate, "estimate")
    truth = _states(truth, "truth")
    if estimate.shape[-2] != truth.shape[-2]:
        raise ValueError(
            f"estimate and truth must be on one grid, got {estimate.shape[-2]} and "
            f"{truth.shape[-2]} times"
        )
    error = estimate - truth
    error[..., ANGLE_STATES] = wrap(error[..., ANGLE_STATES])
    return error


def rmse(error: ArrayLike, axis: int | tuple[int, ...] | None = None) -> NDArray[np.float64]:
    """Root mean square of errors over ``axis`` (all but the state axis by default)."""
    error = np.asarray(error, dtype=float)
    if axis is None:
        axis = tuple(range(error.ndim - 1))
    return np.sqrt(np.mean(error**2, axis=axis))


def nees(error: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
    """Normalised estimation error squared ``e^T P^-1 e`` at each time, shape (..., K).

    Parameters
    ----------
    error : array_like, shape (..., K, n)
        Errors (from :func:`errors`).
    cov : array_like, shape (..., K, n, n)
        The estimator's covariances (a result's ``P``).
    """
    error = np.asarray(error, dtype=float)
    cov = np.asarray(cov, dtype=float)
    if cov.shape[-2:] != (error.shape[-1],) * 2 or cov.shape[:-2] != error.shape[:-1]:
        raise ValueError(f"cov must have shape {(*error.shape, error.shape[-1])}, got {cov.shape}")
    solved = np.linalg.solve(cov, error[..., None])[..., 0]
    return np.sum(error * solved, axis=-1)


def normalised_errors(error: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
    """Each state's squared error over its own variance, ``e_i^2 / P_ii``, shape (..., K, n).

    Their means over runs should be 1; a state whose mean is well above 1 is one the
    estimator is over-confident about.
    """
    error = np.asarray(error, dtype=float)
    variance = np.diagonal(np.asarray(cov, dtype=float), axis1=-2, axis2=-1)
    return error**2 / variance


def estimation_errors(
    result: FilterResult | SmootherResult, truth: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The errors of a result against the truth and their NEES.

    Returns
    -------
    error : numpy.ndarray, shape (..., K, 6)
    nees : numpy.ndarray, shape (..., K)
    """
    error = errors(result.x, truth)
    return error, nees(error, result.P)


def chi2_band(dof: ArrayLike, runs: int, probability: float = 0.95) -> NDArray[np.float64]:
    """Two-sided band of an average of ``runs`` independent chi-square variables.

    The average of ``N`` NEES (or NIS) values with ``n`` degrees of freedom each is
    ``chi2(N n) / N`` if the estimator is consistent (Bar-Shalom, Li and Kirubarajan 2001,
    sec. 5.4): the band is ``chi2.ppf([(1 - p) / 2, (1 + p) / 2], N n) / N``.

    Parameters
    ----------
    dof : array_like of int
        Degrees of freedom of one value (6 for the NEES of the six states; the number of
        samples of an update for NIS).
    runs : int
        ``N``, the number of runs averaged.
    probability : float
        Probability of the band.

    Returns
    -------
    numpy.ndarray, shape (*dof.shape, 2)
        Lower and upper bounds.
    """
    if not 0 < probability < 1:
        raise ValueError(f"probability must be in (0, 1), got {probability}")
    if runs < 1:
        raise ValueError(f"runs must be at least 1, got {runs}")
    dof = np.asarray(dof)
    tails = np.array([(1 - probability) / 2, (1 + probability) / 2])
    return chi2.ppf(tails, runs * dof[..., None]) / runs


def settling_time(t: ArrayLike, error: ArrayLike, tolerance: ArrayLike) -> NDArray[np.float64]:
    """When each state's error enters its tolerance for good, s.

    The first grid time after which ``|error|`` never again exceeds ``tolerance``; 0 if it
    never does, NaN if it still does at the end.

    Parameters
    ----------
    t : array_like, shape (K,)
        The grid.
    error : array_like, shape (..., K, n)
    tolerance : array_like, shape (n,)
        Positive tolerances, in the states' units.

    Returns
    -------
    numpy.ndarray, shape (..., n)
    """
    t = np.asarray(t, dtype=float)
    error = np.asarray(error, dtype=float)
    tolerance = np.asarray(tolerance, dtype=float)
    if np.any(tolerance <= 0):
        raise ValueError("tolerance must be positive")
    outside = np.abs(error) > tolerance
    # Index of the last time outside, per run and state; -1 if never.
    last = t.size - 1 - np.argmax(outside[..., ::-1, :], axis=-2)
    last = np.where(outside.any(axis=-2), last, -1)
    settled = np.where(last < 0, t[0], t[np.minimum(last + 1, t.size - 1)])
    return np.where(last == t.size - 1, np.nan, settled)
