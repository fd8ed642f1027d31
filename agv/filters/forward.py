"""The forward pass that the EKF and the UKF share: walk the events, keep every moment.

A filter supplies two functions, ``predict(mean, cov, event)`` and
``update(mean, cov, event, values)``, for stacks of runs; :func:`forward` starts from the
augmented prior ``(x0, 0), blockdiag(P0, Q)``, calls them event by event, and stores what
the smoothers and the consistency tests need in a :class:`~agv.filters.result.FilterResult`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agv.filters.gaussian import Correction, select_samples
from agv.filters.mixture import Groups
from agv.filters.problem import Problem
from agv.filters.result import Events, FilterResult
from agv.filters.timeline import Event


@dataclass(frozen=True, eq=False)
class Prediction:
    """Moments after a prediction, with what a smoother needs of it.

    Attributes
    ----------
    mean : numpy.ndarray, shape (R, n_a)
    cov : numpy.ndarray, shape (R, n_a, n_a)
    cross_cov : numpy.ndarray, shape (R, n_a, n_a)
        Covariance of the previous event's filtered state with this predicted one.
    transition : numpy.ndarray or None, shape (R, n_a, n_a)
        The Jacobian of the prediction (EKF), or None.
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    cross_cov: NDArray[np.float64]
    transition: NDArray[np.float64] | None


Predict = Callable[[NDArray, NDArray, Event], Prediction]
#: ``decide(values, innovation, innovation_cov) -> (used, rejected)``: which samples an
#: update uses (see :func:`agv.filters.gaussian.select_samples`).
Decide = Callable[[NDArray, NDArray, NDArray], tuple[NDArray, NDArray]]
Update = Callable[[NDArray, NDArray, Event, NDArray, Decide], Correction]


def initial_moments(problem: Problem) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The augmented prior of every run: ``(x0, 0)`` and ``blockdiag(P0, Q)``."""
    n, na = problem.system.state_size, problem.augmented_size
    mean = np.zeros((problem.runs, na))
    mean[:, :n] = problem.x0
    cov = np.zeros((problem.runs, na, na))
    cov[:, :n, :n] = problem.P0
    cov[:, n:, n:] = problem.Q
    return mean, cov


def forward(
    problem: Problem,
    name: str,
    settings: dict[str, Any],
    predict: Predict,
    update: Update,
    *,
    keeps_transition: bool,
    sqrt_fallbacks: Callable[[], NDArray[np.int64]] | None = None,
    groups: Groups | None = None,
) -> FilterResult:
    """Run a filter over every event of ``problem`` and collect its result.

    Parameters
    ----------
    problem : Problem
    name : str
        The filter's name for the result.
    settings : dict
        Its settings, kept in the result.
    predict, update : callable
        The filter's two steps (see the module's docstring).
    keeps_transition : bool
        Whether ``predict`` returns a transition Jacobian to keep.
    sqrt_fallbacks : callable, optional
        Called at the end for the count of square-root fallbacks per run.
    groups : Groups, optional
        When the runs are the components of Gaussian sums: the gate then decides on each
        sample for a whole mixture, from its predictive moments, and every component of it
        uses the same samples, so that their likelihoods stay comparable.
    """
    events = problem.timeline.events
    runs, na, count, width = problem.runs, problem.augmented_size, len(events), 0
    width = problem.timeline.max_records
    predicted_mean = np.empty((runs, count, na))
    predicted_cov = np.empty((runs, count, na, na))
    filtered_mean = np.empty((runs, count, na))
    filtered_cov = np.empty((runs, count, na, na))
    cross_cov = np.zeros((runs, count, na, na))
    transition = np.empty((runs, count, na, na)) if keeps_transition else None
    innovation = np.full((runs, count, width), np.nan)
    innovation_cov = np.zeros((runs, count, width, width))
    used = np.zeros((runs, count, width), dtype=bool)
    rejected = np.zeros((runs, count, width), dtype=bool)
    nis = np.zeros((runs, count))
    log_likelihood = np.zeros((runs, count))
    sensors = np.full((count, width), "", dtype="<U8")

    mean, cov = initial_moments(problem)
    if transition is not None:
        transition[:, 0] = np.eye(na)
    values = problem.values
    if groups is None:

        def decide(values: NDArray, innovation: NDArray, innovation_cov: NDArray):
            return select_samples(values, innovation, innovation_cov, problem.gate_threshold)

    else:
        log_weights = np.tile(np.log(groups.weights), groups.runs)

        def decide(values: NDArray, innovation: NDArray, innovation_cov: NDArray):
            return groups.select(
                values, innovation, innovation_cov, log_weights, problem.gate_threshold
            )

    for j, event in enumerate(events):
        if j:
            prediction = predict(mean, cov, event)
            mean, cov = prediction.mean, prediction.cov
            cross_cov[:, j] = prediction.cross_cov
            if transition is not None:
                transition[:, j] = prediction.transition
        predicted_mean[:, j] = mean
        predicted_cov[:, j] = cov
        size = event.records.size
        if size:
            correction = update(mean, cov, event, values[:, event.records], decide)
            mean, cov = correction.mean, correction.cov
            if groups is not None:
                log_weights += correction.log_likelihood
            innovation[:, j, :size] = correction.innovation
            innovation_cov[:, j, :size, :size] = correction.innovation_cov
            used[:, j, :size] = correction.used
            rejected[:, j, :size] = correction.rejected
            nis[:, j] = correction.nis
            log_likelihood[:, j] = correction.log_likelihood
            sensors[j, :size] = event.sensors
        filtered_mean[:, j] = mean
        filtered_cov[:, j] = cov

    squeeze = _squeezer(problem.batch)
    n = problem.system.state_size
    grid = problem.timeline.grid_events
    result_events = Events(
        time=problem.timeline.times,
        fresh_noise=problem.timeline.fresh_noise,
        sensors=sensors,
        predicted_mean=squeeze(predicted_mean),
        predicted_cov=squeeze(predicted_cov),
        filtered_mean=squeeze(filtered_mean),
        filtered_cov=squeeze(filtered_cov),
        cross_cov=squeeze(cross_cov),
        transition=None if transition is None else squeeze(transition),
        innovation=squeeze(innovation),
        innovation_cov=squeeze(innovation_cov),
        used=squeeze(used),
        rejected=squeeze(rejected),
        nis=squeeze(nis),
        dof=squeeze(used.sum(axis=-1)),
        log_likelihood=squeeze(log_likelihood),
    )
    fallbacks = np.zeros(runs, dtype=int) if sqrt_fallbacks is None else sqrt_fallbacks()
    return FilterResult(
        name=name,
        scenario=problem.scenario,
        settings=settings,
        t=problem.scenario.grid,
        x=squeeze(filtered_mean[:, grid, :n]),
        P=squeeze(filtered_cov[:, grid, :n, :n]),
        grid_events=grid,
        events=result_events,
        sqrt_fallbacks=squeeze(fallbacks),
    )


def _squeezer(batch: bool) -> Callable[[NDArray], NDArray]:
    """Drop the runs axis of a single run's arrays."""
    if batch:
        return lambda array: array
    return lambda array: array[0]
