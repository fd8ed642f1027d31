"""The forward pass that the EKF and the UKF share: walk the events, keep the moments.

A filter supplies two functions, ``predict(mean, cov, event)`` and
``update(mean, cov, event, values, decide)``, for stacks of runs; :func:`forward` starts
from the augmented prior ``(x0, 0), blockdiag(P0, Q)``, calls them event by event, and
stores what the smoothers and the consistency tests need in a
:class:`~agv.filters.result.FilterResult`.

With ``store="all"`` every event's moments are kept (a smoother needs them) with the EKF's
transition Jacobians; ``store="smoother"`` keeps what a smoother needs and no Jacobians;
``store="grid"`` only the moments at the grid times and the innovations, which is what a
Monte Carlo evaluation of the filter needs, at a small fraction of the memory.

When the runs are the components of Gaussian sums (``groups``), the mixtures are formed
event by event: the components' weights are updated with their innovations' densities,
the gate decides for each mixture as a whole, and the mixtures' moments and innovations
are what is kept (with the components' own run, when every event is stored).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from agv.filters.gaussian import Correction, log_sum_exp, select_samples
from agv.filters.mixture import Groups, merge
from agv.filters.problem import Problem
from agv.filters.result import Events, FilterResult
from agv.filters.timeline import Event

Store = Literal["all", "smoother", "grid"]
STORES = ("all", "smoother", "grid")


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


def check_store(store: str) -> None:
    """Raise ValueError unless ``store`` names what a forward pass keeps."""
    if store not in STORES:
        raise ValueError(f"store must be one of {STORES}, got {store!r}")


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
    store: Store = "all",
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
        When the runs are the components of Gaussian sums.
    store : {"all", "smoother", "grid"}
        Which moments to keep (see the module's docstring).
    """
    check_store(store)
    events = problem.timeline.events
    if groups is None:
        recorder = _Recorder(problem, store, keeps_transition and store == "all")
        decide = recorder.decide
    else:
        keeps = keeps_transition and store == "all"
        components = _Recorder(problem, "all", keeps) if store != "grid" else None
        recorder = _MixtureRecorder(problem, store, groups, components)
        decide = recorder.decide
    mean, cov = initial_moments(problem)
    values = problem.values
    for j, event in enumerate(events):
        if j:
            prediction = predict(mean, cov, event)
            mean, cov = prediction.mean, prediction.cov
            recorder.predicted(j, prediction)
        else:
            recorder.predicted(j, Prediction(mean, cov, np.zeros_like(cov), _identity(cov)))
        if event.records.size:
            correction = update(mean, cov, event, values[:, event.records], decide)
            mean, cov = correction.mean, correction.cov
            recorder.updated(j, event, correction)
        recorder.filtered(j, mean, cov)
    fallbacks = np.zeros(problem.runs, dtype=int) if sqrt_fallbacks is None else sqrt_fallbacks()
    return recorder.result(name, settings, fallbacks)


def _identity(cov: NDArray) -> NDArray:
    return np.broadcast_to(np.eye(cov.shape[-1]), cov.shape)


def _squeezer(batch: bool) -> Callable[[NDArray | None], NDArray | None]:
    """Drop the runs axis of a single run's arrays."""
    if batch:
        return lambda array: array
    return lambda array: None if array is None else array[0]


class _Recorder:
    """The arrays a forward pass fills, for one filter run over stacked runs."""

    def __init__(
        self,
        problem: Problem,
        store: Store,
        keeps_transition: bool,
        runs: int | None = None,
        batch: bool | None = None,
    ) -> None:
        self.problem = problem
        self.batch = problem.batch if batch is None else batch
        runs = problem.runs if runs is None else runs
        na = problem.augmented_size
        count = len(problem.timeline.events)
        width = problem.timeline.max_records
        self.every = store != "grid"
        shape = (runs, count) if self.every else (runs, 0)
        self.predicted_mean = np.empty((*shape, na))
        self.predicted_cov = np.empty((*shape, na, na))
        self.filtered_mean = np.empty((*shape, na))
        self.filtered_cov = np.empty((*shape, na, na))
        self.cross_cov = np.zeros((*shape, na, na))
        self.transition = np.empty((*shape, na, na)) if keeps_transition else None
        grid = problem.timeline.grid_events
        self.grid_slot = np.full(count, -1)
        self.grid_slot[grid] = np.arange(grid.size)
        self.grid_mean = np.empty((runs, grid.size, na))
        self.grid_cov = np.empty((runs, grid.size, na, na))
        self.innovation = np.full((runs, count, width), np.nan)
        self.innovation_cov = np.zeros((runs, count, width, width))
        self.used = np.zeros((runs, count, width), dtype=bool)
        self.rejected = np.zeros((runs, count, width), dtype=bool)
        self.nis = np.zeros((runs, count))
        self.log_likelihood = np.zeros((runs, count))
        self.sensors = np.full((count, width), "", dtype="<U8")

    def decide(self, values: NDArray, innovation: NDArray, innovation_cov: NDArray):
        return select_samples(values, innovation, innovation_cov, self.problem.gate_threshold)

    def predicted(self, j: int, prediction: Prediction) -> None:
        if self.every:
            self.predicted_mean[:, j] = prediction.mean
            self.predicted_cov[:, j] = prediction.cov
            self.cross_cov[:, j] = prediction.cross_cov
            if self.transition is not None:
                self.transition[:, j] = prediction.transition

    def updated(self, j: int, event: Event, correction: Correction) -> None:
        size = event.records.size
        self.innovation[:, j, :size] = correction.innovation
        self.innovation_cov[:, j, :size, :size] = correction.innovation_cov
        self.used[:, j, :size] = correction.used
        self.rejected[:, j, :size] = correction.rejected
        self.nis[:, j] = correction.nis
        self.log_likelihood[:, j] = correction.log_likelihood
        self.sensors[j, :size] = event.sensors

    def filtered(self, j: int, mean: NDArray, cov: NDArray) -> None:
        if self.every:
            self.filtered_mean[:, j] = mean
            self.filtered_cov[:, j] = cov
        slot = self.grid_slot[j]
        if slot >= 0:
            self.grid_mean[:, slot] = mean
            self.grid_cov[:, slot] = cov

    def events(self, squeeze: Callable) -> Events:
        timeline = self.problem.timeline
        kept = (lambda a: squeeze(a)) if self.every else (lambda a: None)
        return Events(
            time=timeline.times,
            fresh_noise=timeline.fresh_noise,
            sensors=self.sensors,
            predicted_mean=kept(self.predicted_mean),
            predicted_cov=kept(self.predicted_cov),
            filtered_mean=kept(self.filtered_mean),
            filtered_cov=kept(self.filtered_cov),
            cross_cov=kept(self.cross_cov),
            transition=None if self.transition is None else kept(self.transition),
            innovation=squeeze(self.innovation),
            innovation_cov=squeeze(self.innovation_cov),
            used=squeeze(self.used),
            rejected=squeeze(self.rejected),
            nis=squeeze(self.nis),
            dof=squeeze(self.used.sum(axis=-1)),
            log_likelihood=squeeze(self.log_likelihood),
        )

    def result(self, name: str, settings: dict[str, Any], fallbacks: NDArray) -> FilterResult:
        problem = self.problem
        squeeze = _squeezer(self.batch)
        n = problem.system.state_size
        return FilterResult(
            name=name,
            scenario=problem.scenario,
            settings=settings,
            t=problem.scenario.grid,
            x=squeeze(self.grid_mean[:, :, :n]),
            P=squeeze(self.grid_cov[:, :, :n, :n]),
            grid_events=problem.timeline.grid_events,
            events=self.events(squeeze),
            sqrt_fallbacks=squeeze(fallbacks),
        )


class _MixtureRecorder(_Recorder):
    """The mixtures of ``groups``' components, formed event by event.

    Its own arrays are the mixtures' (one per run of the original problem); the
    components' run is kept by ``components`` when every event is stored.
    """

    def __init__(
        self, problem: Problem, store: Store, groups: Groups, components: _Recorder | None
    ) -> None:
        super().__init__(problem, store, False, runs=groups.runs, batch=groups.batch)
        self.cross_cov = None
        self.groups = groups
        self.components = components
        count = len(problem.timeline.events)
        self.log_weights = np.tile(np.log(groups.weights), (groups.runs, 1))
        self.weights = np.empty((groups.runs, groups.weights.size, count))
        self.angles = tuple(problem.system.angle_states)

    def _split(self, array: NDArray) -> NDArray:
        return array.reshape(self.groups.runs, self.groups.weights.size, *array.shape[1:])

    def _normalised(self) -> NDArray:
        return np.exp(self.log_weights - log_sum_exp(self.log_weights, axis=1))

    def decide(self, values: NDArray, innovation: NDArray, innovation_cov: NDArray):
        return self.groups.select(
            values,
            innovation,
            innovation_cov,
            self.log_weights.ravel(),
            self.problem.gate_threshold,
        )

    def predicted(self, j: int, prediction: Prediction) -> None:
        if self.components is not None:
            self.components.predicted(j, prediction)
        if self.every:
            mean, cov = merge(
                self._normalised(), self._split(prediction.mean), self._split(prediction.cov),
                self.angles,
            )  # fmt: skip
            self.predicted_mean[:, j] = mean
            self.predicted_cov[:, j] = cov

    def updated(self, j: int, event: Event, correction: Correction) -> None:
        if self.components is not None:
            self.components.updated(j, event, correction)
        size = event.records.size
        predictive = self._normalised()[:, :, None]
        used = self._split(correction.used).all(axis=1)
        innovation = np.where(used[:, None], self._split(correction.innovation), 0.0)
        mean = np.sum(predictive * innovation, axis=1)
        deviations = innovation - mean[:, None]
        spread = deviations[..., :, None] * deviations[..., None, :]
        cov = np.sum(
            predictive[..., None] * (self._split(correction.innovation_cov) + spread), axis=1
        )
        both = used[:, :, None] & used[:, None, :]
        cov = np.where(both, cov, 0.0)
        solvable = cov + np.where(used, 0.0, 1.0)[:, :, None] * np.eye(size)
        self.innovation[:, j, :size] = np.where(used, mean, np.nan)
        self.innovation_cov[:, j, :size, :size] = cov
        self.used[:, j, :size] = used
        self.rejected[:, j, :size] = self._split(correction.rejected).any(axis=1)
        self.nis[:, j] = np.sum(mean * np.linalg.solve(solvable, mean[..., None])[..., 0], axis=1)
        component_log_likelihood = self._split(correction.log_likelihood)
        log_predictive = self.log_weights - log_sum_exp(self.log_weights, axis=1)
        self.log_likelihood[:, j] = log_sum_exp(log_predictive + component_log_likelihood, 1)[:, 0]
        self.log_weights = self.log_weights + component_log_likelihood
        self.sensors[j, :size] = event.sensors

    def filtered(self, j: int, mean: NDArray, cov: NDArray) -> None:
        if self.components is not None:
            self.components.filtered(j, mean, cov)
        weights = self._normalised()
        self.weights[:, :, j] = weights
        slot = self.grid_slot[j]
        if self.every or slot >= 0:
            mixed_mean, mixed_cov = merge(weights, self._split(mean), self._split(cov), self.angles)
            super().filtered(j, mixed_mean, mixed_cov)

    def result(self, name: str, settings: dict[str, Any], fallbacks: NDArray) -> FilterResult:
        squeeze = _squeezer(self.groups.batch)
        components = None
        if self.components is not None:
            components = self.components.result(name, settings, fallbacks)
        mixed = super().result(
            name,
            {**settings, "components": self.groups.weights.size},
            self._split(fallbacks).sum(axis=1),
        )
        return replace(mixed, components=components, weights=squeeze(self.weights))
