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
    return _smooth(result, "rts", ("ekf", "iekf"))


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
    return _smooth(result, "urts", ("ukf",))


def _smooth(result: FilterResult, name: str, filters: tuple[str, ...]) -> SmootherResult:
    if not isinstance(result, FilterResult):
        raise TypeError(f"result must be a FilterResult, got {type(result).__name__}")
    if result.name not in filters:
        raise ValueError(f"{name} smooths the results of {filters}, got one of {result.name!r}")
    if result.events.filtered_mean is None and result.components is None:
        raise ValueError(
            f"{name} needs every event's moments: run the filter with store='all' or 'smoother' "
            "(this result kept only the grid's)"
        )
    if result.settings.get("components", 1) > 1:
        return _smooth_mixture(result, name, filters)
    events = result.events
    batch = result.runs is not None
    lead = (lambda a: a) if batch else (lambda a: a[None])
    filtered_mean, filtered_cov = lead(events.filtered_mean), lead(events.filtered_cov)
    predicted_mean, predicted_cov = lead(events.predicted_mean), lead(events.predicted_cov)
    cross = lead(events.cross_cov)
    n = result.x.shape[-1]
    angles = _angle_states(result)
    mean = filtered_mean.copy()
    cov = filtered_cov.copy()
    for j in range(mean.shape[1] - 1, 0, -1):
        # Gain of event j - 1 from the prediction into event j.
        if events.fresh_noise[j]:
            gain = np.zeros_like(cross[:, j])
            gain[:, :, :n] = _right_solve(cross[:, j][:, :, :n], predicted_cov[:, j][:, :n, :n])
        else:
            gain = _right_solve(cross[:, j], predicted_cov[:, j])
        difference = wrap_columns(mean[:, j] - predicted_mean[:, j], angles)
        mean[:, j - 1] = filtered_mean[:, j - 1] + np.einsum("rab,rb->ra", gain, difference)
        change = cov[:, j] - predicted_cov[:, j]
        cov[:, j - 1] = symmetrize(filtered_cov[:, j - 1] + gain @ change @ np.swapaxes(gain, 1, 2))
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


def _smooth_mixture(result: FilterResult, name: str, filters: tuple[str, ...]) -> SmootherResult:
    """Smooth each component and mix them with the final weights: the components are
    hypotheses about the start, so given every sample their weights are the last ones."""
    components = _smooth(result.components, name, filters)
    batch = result.runs is not None
    final = result.weights[..., -1] if batch else result.weights[None, :, -1]
    runs, count = final.shape
    angles = _angle_states(result)

    def mixed(means: NDArray, covs: NDArray) -> tuple[NDArray, NDArray]:
        means = means.reshape(runs, count, *means.shape[1:])
        covs = covs.reshape(runs, count, *covs.shape[1:])
        weights = final.reshape(runs, count, *([1] * (means.ndim - 3)))
        return merge(np.broadcast_to(weights, means.shape[:-1]), means, covs, angles)

    x, P = mixed(components.x, components.P)
    event_mean, event_cov = mixed(components.event_mean, components.event_cov)
    squeeze = (lambda a: a) if batch else (lambda a: a[0])
    return SmootherResult(
        name=name,
        filter=result,
        t=result.t,
        x=squeeze(x),
        P=squeeze(P),
        event_mean=squeeze(event_mean),
        event_cov=squeeze(event_cov),
    )


def _right_solve(cross: NDArray, cov: NDArray) -> NDArray:
    """``cross cov^-1`` for symmetric ``cov``, by a linear solve."""
    return np.swapaxes(np.linalg.solve(cov, np.swapaxes(cross, 1, 2)), 1, 2)


def _angle_states(result: FilterResult) -> tuple[int, ...]:
    return tuple(result.settings.get("angle_states", ()))
