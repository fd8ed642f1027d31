"""How good an estimate is: errors against the truth, RMSE, NEES and NIS with their
chi-square bands, settling times, the runs with the wrong sign, and what broke.

Every function works on arrays with any leading axes (runs of a batch, configurations):
states ``(..., K, n)`` on the scenario's grid, as :class:`agv.simulation.Run` and the
filters' results give them, so that an error is ``estimate - truth`` with no interpolation.
Angles are compared on the circle: their errors are wrapped into ``[-pi, pi]``. Which
states are angles is an argument, the AGV's heading and steering angle
(:data:`agv.model.ANGLE_STATES`) by default; a result knows its model's
(``result.angle_states``). :mod:`agv.montecarlo` evaluates estimators over many runs with
these.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from agv.filters.gaussian import wrap
from agv.filters.result import FilterResult, SmootherResult
from agv.model import ANGLE_STATES


def _states(value: ArrayLike, name: str) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.ndim < 2:
        raise ValueError(f"{name} must have shape (..., K, n), got {array.shape}")
    return array


def errors(
    estimate: ArrayLike, truth: ArrayLike, angle_states: Sequence[int] = ANGLE_STATES
) -> NDArray[np.float64]:
    """``estimate - truth`` with the angle errors wrapped, shape (..., K, n).

    Parameters
    ----------
    estimate : array_like, shape (..., K, n)
        Estimated states on the grid (a result's ``x``).
    truth : array_like, shape (..., K, n)
        True states on the same grid (a run's ``x``); broadcast against ``estimate``.
    angle_states : sequence of int
        The states that are angles; the AGV's by default.
    """
    estimate = _states(estimate, "estimate")
    truth = _states(truth, "truth")
    if estimate.shape[-1] != truth.shape[-1]:
        raise ValueError(
            f"estimate and truth must have the same states, got {estimate.shape[-1]} and "
            f"{truth.shape[-1]}"
        )
    if estimate.shape[-2] != truth.shape[-2]:
        raise ValueError(
            f"estimate and truth must be on one grid, got {estimate.shape[-2]} and "
            f"{truth.shape[-2]} times"
        )
    angles = list(angle_states)
    if any(not 0 <= i < truth.shape[-1] for i in angles):
        raise ValueError(f"angle_states must index the {truth.shape[-1]} states, got {angles}")
    error = estimate - truth
    error[..., angles] = wrap(error[..., angles])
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
    """The errors of a result against the truth (its model's angles wrapped) and their NEES.

    Returns
    -------
    error : numpy.ndarray, shape (..., K, n)
    nees : numpy.ndarray, shape (..., K)
    """
    error = errors(result.x, truth, result.angle_states)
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


def wrong_sign_fraction(
    truth: ArrayLike, estimate: ArrayLike, threshold: float
) -> NDArray[np.float64]:
    """Of the runs with ``|y| > threshold``, the fraction whose estimate has the other sign.

    Parameters
    ----------
    truth, estimate : array_like, shape (N, K)
        True and estimated value (the AGV's ``y``, m) of each run at each time; only the
        estimate's sign is read, so its sign alone (-1, 0, 1) will do.
    threshold : float
        Runs closer to 0 than this are left out (their sign is noise).

    Returns
    -------
    numpy.ndarray, shape (K,)
        NaN where no run is far enough from 0.
    """
    truth = np.asarray(truth, dtype=float)
    estimate = np.asarray(estimate, dtype=float)
    if truth.ndim != 2 or estimate.shape != truth.shape:
        raise ValueError(
            f"truth and estimate must have one shape (N, K), got {truth.shape} and {estimate.shape}"
        )
    far = np.abs(truth) > threshold
    wrong = far & (np.sign(estimate) != np.sign(truth))
    count = far.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, wrong.sum(axis=0) / count, np.nan)


@dataclass(frozen=True)
class Failures:
    """What broke in a filter's (or smoother's) run, counted over its grid times.

    Attributes
    ----------
    nan : numpy.ndarray of int, shape (...)
        Grid times whose estimate or covariance holds a NaN or an infinity, per run.
    not_positive_definite : numpy.ndarray of int, shape (...)
        Grid times whose covariance is finite but not symmetric positive definite (its
        smallest eigenvalue is not positive), per run.
    """

    nan: NDArray[np.int64]
    not_positive_definite: NDArray[np.int64]

    @property
    def total(self) -> int:
        """Both counts, summed over every run."""
        return int(self.nan.sum() + self.not_positive_definite.sum())


def failures(result: FilterResult | SmootherResult) -> Failures:
    """Count the NaN estimates and the covariances that are not positive definite.

    Parameters
    ----------
    result : FilterResult or SmootherResult
        One run or a batch; its grid moments ``x`` and ``P`` are checked.

    Returns
    -------
    Failures
        Counts per run (a single run's are 0-d arrays).
    """
    if not isinstance(result, FilterResult | SmootherResult):
        raise TypeError(f"result must be a filter's or smoother's, got {type(result).__name__}")
    x, P = np.asarray(result.x), np.asarray(result.P)
    finite = np.isfinite(x).all(axis=-1) & np.isfinite(P).all(axis=(-2, -1))
    symmetric = np.all(P == np.swapaxes(P, -1, -2), axis=(-2, -1))
    smallest = np.linalg.eigvalsh(np.where(finite[..., None, None], P, 1.0))[..., 0]
    bad = finite & ~(symmetric & (smallest > 0))
    return Failures(nan=np.sum(~finite, axis=-1), not_positive_definite=np.sum(bad, axis=-1))
