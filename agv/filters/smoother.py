"""Rauch-Tung-Striebel smoothing of a forward pass: the EKF's RTS and the unscented RTS.

Both smoothers are the same backward recursion over the events (Sarkka 2013, ch. 8 and 9):

    G_j = C_(j+1) (P^-_(j+1))^-1,
    m^s_j = m_j + G_j (m^s_(j+1) - m^-_(j+1)),
    P^s_j = P_j + G_j (P^s_(j+1) - P^-_(j+1)) G_j^T,

where ``m_j, P_j`` are the filtered moments of event ``j``, ``m^-_(j+1), P^-_(j+1)`` the
predicted ones of the next event, and ``C_(j+1)`` their cross-covariance under the
prediction. For the EKF ``C_(j+1) = P_j A_(j+1)^T`` with the transition Jacobian, which
makes ``G_j = P_j A^T (P^-)^-1``, the RTS gain; for the UKF ``C`` is the sigma points'
cross-covariance, which makes it Sarkka's unscented RTS smoother. Gains come from linear
solves. At a grid time the next step's noise is fresh, independent of everything before, so
only the vehicle's block of ``P^-`` is solved with and the noise's columns of ``G`` are zero.

:func:`smooth` is the recursion on arrays, which any caller can feed; :func:`rts` and
:func:`urts` feed it a filter's result. A Gaussian sum is smoothed component by component
and mixed with the final weights (:func:`mix`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from agv.filters.gaussian import symmetrize, wrap_columns
from agv.filters.mixture import merge
from agv.filters.result import FilterResult, SmootherResult


def rts(result: FilterResult) -> SmootherResult:
    """The Rauch-Tung-Striebel smoother of an EKF run (or batch).

    Parameters
    ----------
    result : FilterResult
        An :func:`agv.filters.ekf` result.

    Returns
    -------
    SmootherResult
        On the same grid as the filter.
    """
    return _smoothed(result, "rts", ("ekf", "iekf"))


def urts(result: FilterResult) -> SmootherResult:
    """The unscented Rauch-Tung-Striebel smoother of a UKF run (or batch).

    Parameters
    ----------
    result : FilterResult
        An :func:`agv.filters.ukf` result.

    Returns
    -------
    SmootherResult
    """
    return _smoothed(result, "urts", ("ukf",))


def smooth(
    filtered_mean: NDArray,
    filtered_cov: NDArray,
    predicted_mean: NDArray,
    predicted_cov: NDArray,
    cross_cov: NDArray,
    fresh_noise: NDArray[np.bool_],
    state_size: int,
    angle_states: tuple[int, ...] = (),
) -> tuple[NDArray, NDArray]:
    """The backward recursion of the module's docstring over ``J`` events, of every run.

    Parameters
    ----------
    filtered_mean, predicted_mean : numpy.ndarray, shape (R, J, n_a)
        The forward pass's moments after and before each event's update.
    filtered_cov, predicted_cov : numpy.ndarray, shape (R, J, n_a, n_a)
    cross_cov : numpy.ndarray, shape (R, J, n_a, n_a)
        ``C_j``, the cross-covariance of event ``j - 1``'s filtered state with event
        ``j``'s predicted one (unused for the first event).
    fresh_noise : numpy.ndarray of bool, shape (J,)
        The grid times, where the input noise (the last ``n_a - state_size`` coordinates)
        is fresh.
    state_size : int
        ``n``, the states before the noise.
    angle_states : tuple of int
        Coordinates whose differences are wrapped.

    Returns
    -------
    mean : numpy.ndarray, shape (R, J, n_a)
        The smoothed means, given every event's samples.
    cov : numpy.ndarray, shape (R, J, n_a, n_a)
    """
    n = state_size
    mean = filtered_mean.copy()
    cov = filtered_cov.copy()
    for j in range(mean.shape[1] - 1, 0, -1):
        # Gain of event j - 1 from the prediction into event j.
        if fresh_noise[j]:
            gain = np.zeros_like(cross_cov[:, j])
            gain[:, :, :n] = _right_solve(cross_cov[:, j][:, :, :n], predicted_cov[:, j][:, :n, :n])
        else:
            gain = _right_solve(cross_cov[:, j], predicted_cov[:, j])
        difference = wrap_columns(mean[:, j] - predicted_mean[:, j], angle_states)
        mean[:, j - 1] = filtered_mean[:, j - 1] + np.einsum("rab,rb->ra", gain, difference)
        change = cov[:, j] - predicted_cov[:, j]
        cov[:, j - 1] = symmetrize(filtered_cov[:, j - 1] + gain @ change @ np.swapaxes(gain, 1, 2))
    return mean, cov


def mix(
    weights: NDArray, means: NDArray, covs: NDArray, angle_states: tuple[int, ...] = ()
) -> tuple[NDArray, NDArray]:
    """Smoothed Gaussian sums: the components' smoothed moments mixed with the final
    weights (a component is a hypothesis about the start, so given every sample its weight
    is the last one).

    Parameters
    ----------
    weights : numpy.ndarray, shape (R, K)
        The components' final weights.
    means : numpy.ndarray, shape (R K, J, n_a)
        The components' smoothed means, run-major.
    covs : numpy.ndarray, shape (R K, J, n_a, n_a)
    angle_states : tuple of int

    Returns
    -------
    mean : numpy.ndarray, shape (R, J, n_a)
    cov : numpy.ndarray, shape (R, J, n_a, n_a)
    """
    runs, count = weights.shape
    means = means.reshape(runs, count, *means.shape[1:])
    covs = covs.reshape(runs, count, *covs.shape[1:])
    each = np.broadcast_to(weights[:, :, None], means.shape[:-1])
    return merge(each, means, covs, angle_states)


def _smoothed(result: FilterResult, name: str, filters: tuple[str, ...]) -> SmootherResult:
    """Check ``result``, smooth its events (each component's, for a Gaussian sum) and read
    the estimate on the grid."""
    if not isinstance(result, FilterResult):
        raise TypeError(f"result must be a FilterResult, got {type(result).__name__}")
    if result.name not in filters:
        raise ValueError(f"{name} smooths the results of {filters}, got one of {result.name!r}")
    if result.events.filtered_mean is None and result.components is None:
        raise ValueError(
            f"{name} needs every event's moments: run the filter with store='all' or 'smoother' "
            "(this result kept only the grid's)"
        )
    batch = result.runs is not None
    if result.options.mixture_size > 1:
        if result.components is None:
            raise ValueError(
                f"{name} smooths a Gaussian sum's components: this one was merged or pruned "
                "(merge, prune) and kept no components' run"
            )
        means, covs = _smoothed_events(result.components)
        final = result.weights[..., -1] if batch else result.weights[None, :, -1]
        mean, cov = mix(final, means, covs, result.angle_states)
    else:
        mean, cov = _smoothed_events(result)
    n = result.x.shape[-1]
    grid = result.grid_events
    squeeze = (lambda a: a) if batch else (lambda a: a[0])
    return SmootherResult(
        name=name,
        filter=result,
        t=result.t,
        x=squeeze(mean[:, grid, :n]),
        P=squeeze(cov[:, grid, :n, :n]),
        event_mean=squeeze(mean),
        event_cov=squeeze(cov),
    )


def _smoothed_events(result: FilterResult) -> tuple[NDArray, NDArray]:
    """:func:`smooth` of a single-Gaussian result's events, with a runs axis in front."""
    events = result.events
    lead = (lambda a: a) if result.runs is not None else (lambda a: a[None])
    return smooth(
        lead(events.filtered_mean),
        lead(events.filtered_cov),
        lead(events.predicted_mean),
        lead(events.predicted_cov),
        lead(events.cross_cov),
        events.fresh_noise,
        result.x.shape[-1],
        result.angle_states,
    )


def _right_solve(cross: NDArray, cov: NDArray) -> NDArray:
    """``cross cov^-1`` for symmetric ``cov``, by a linear solve."""
    return np.swapaxes(np.linalg.solve(cov, np.swapaxes(cross, 1, 2)), 1, 2)
