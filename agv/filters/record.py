"""What a filter's loop keeps of every event, and the result it makes of it.

A filter's loop over the events (:func:`agv.filters.extended.run`,
:func:`agv.filters.unscented.run`) hands each step's outcome to a recorder: the prediction
into an event (:meth:`Recorder.predicted`), the update at it (:meth:`Recorder.updated`)
and the moments it leaves (:meth:`Recorder.filtered`), which returns the moments the loop
goes on with. :func:`start` makes the recorder a problem needs and records the prior as
the first event's prediction; its ``gate`` is what the loop's updates ask which samples
to use, and its ``values`` are the samples of the stacked runs it goes on with.

With ``store="all"`` (or ``"smoother"``, the same) every event's moments are kept, which
a smoother needs; with ``store="grid"`` only the moments at the grid times and every
event's innovations, what a Monte Carlo evaluation needs, in a small fraction of the memory.

When the runs are the components of Gaussian sums (``problem.mixture``),
:class:`MixtureRecorder` forms the mixtures event by event: the components' weights are
updated with their innovations' densities (:class:`agv.filters.mixture.MixtureWeights`),
the gate decides for each mixture as a whole (:class:`agv.filters.mixture.MixtureGate`) or,
with a clutter density, for each component (and a component's rejected samples weigh it by
that density), and the mixtures' moments and innovations are what is kept (with the
components' own run, when every event is stored). With ``merge`` or ``prune`` the sums are
reduced after every grid step (:mod:`agv.filters.reduction`): the stacked runs the loop
goes on with are then the components kept.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from agv.filters.gate import ChiSquareGate, Gate, ReopeningGate
from agv.filters.gaussian import Correction, log_sum_exp
from agv.filters.mixture import MixtureGate, MixtureWeights, clutter_log_likelihood, merge
from agv.filters.options import FilterOptions, Store
from agv.filters.problem import Problem
from agv.filters.reduction import reduce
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
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    cross_cov: NDArray[np.float64]


def start(problem: Problem, options: FilterOptions, mean: NDArray, cov: NDArray) -> Recorder:
    """The recorder of ``problem`` with ``options`` (a :class:`MixtureRecorder` for Gaussian
    sums), with the prior ``mean, cov`` recorded as the first event's prediction."""
    store = options.store
    if problem.mixture is None:
        recorder = Recorder(problem, options, runs=problem.runs, batch=problem.batch)
    else:
        everything = None
        if store != "grid" and not options.reduces:
            alone = single_options(options, "all")
            everything = Recorder(problem, alone, runs=problem.runs, batch=True)
        recorder = MixtureRecorder(problem, options, everything)
    recorder.predicted(0, Prediction(mean, cov, np.zeros_like(cov)))
    return recorder


def single_options(options: FilterOptions, store: Store) -> FilterOptions:
    """``options`` of one component of a Gaussian sum: a single Gaussian, ``store``."""
    return replace(
        options, components=1, lateral_components=1, clutter=None, merge=None, prune=None,
        store=store,
    )  # fmt: skip


def reopening(gate: Gate, options: FilterOptions) -> Gate:
    """``gate``, opened after ``options.reopen`` refusals in a row if that is set."""
    return gate if options.reopen is None else ReopeningGate(gate, options.reopen)


def _squeezer(batch: bool) -> Callable[[NDArray | None], NDArray | None]:
    """Drop the runs axis of a single run's arrays."""
    if batch:
        return lambda array: array
    return lambda array: None if array is None else array[0]


class Recorder:
    """The arrays a filter's loop fills, for one filter run over stacked runs.

    Parameters
    ----------
    problem : Problem
    options : FilterOptions
        The filter's: its ``store`` and how its gate decides.
    runs : int
        Runs of the arrays (the problem's, or the mixtures' for a Gaussian sum).
    batch : bool
        Whether the result keeps the runs axis.
    keeps_cross : bool
        Whether to keep the predictions' cross-covariances (a smoother's need).
    """

    def __init__(
        self,
        problem: Problem,
        options: FilterOptions,
        runs: int,
        batch: bool,
        keeps_cross: bool = True,
    ) -> None:
        self.problem = problem
        self.batch = batch
        #: Which samples the loop's updates use.
        self.gate: Gate = reopening(ChiSquareGate(problem.gate_threshold), options)
        #: The samples of the stacked runs the loop filters.
        self.values = problem.values
        #: Square roots that needed the eigen-decomposition, per run (the UKF's).
        self.fallbacks = np.zeros(runs, dtype=int)
        na = problem.augmented_size
        timeline = problem.timeline
        count, width = timeline.records.shape
        self.every = options.store != "grid"
        shape = (runs, count) if self.every else (runs, 0)
        self.predicted_mean = np.empty((*shape, na))
        self.predicted_cov = np.empty((*shape, na, na))
        self.filtered_mean = np.empty((*shape, na))
        self.filtered_cov = np.empty((*shape, na, na))
        self.cross_cov = np.zeros((*shape, na, na)) if keeps_cross else None
        grid = timeline.grid_events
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

    def predicted(self, j: int, prediction: Prediction) -> None:
        """Keep the prediction into event ``j``."""
        if self.every:
            self.predicted_mean[:, j] = prediction.mean
            self.predicted_cov[:, j] = prediction.cov
            if self.cross_cov is not None:
                self.cross_cov[:, j] = prediction.cross_cov

    def updated(self, j: int, event: Event, correction: Correction) -> None:
        """Keep the update at event ``j``: its innovations and what the gate decided."""
        size = event.records.size
        self.innovation[:, j, :size] = correction.innovation
        self.innovation_cov[:, j, :size, :size] = correction.innovation_cov
        self.used[:, j, :size] = correction.used
        self.rejected[:, j, :size] = correction.rejected
        self.nis[:, j] = correction.nis
        self.log_likelihood[:, j] = correction.log_likelihood

    def fell_back(self, fallback: NDArray[np.bool_]) -> None:
        """Count the stacked runs whose square root needed the eigen-decomposition."""
        self.fallbacks += fallback

    def filtered(self, j: int, mean: NDArray, cov: NDArray) -> tuple[NDArray, NDArray]:
        """Keep the moments event ``j`` leaves; they are the ones the loop goes on with."""
        if self.every:
            self.filtered_mean[:, j] = mean
            self.filtered_cov[:, j] = cov
        slot = self.grid_slot[j]
        if slot >= 0:
            self.grid_mean[:, slot] = mean
            self.grid_cov[:, slot] = cov
        return mean, cov

    def _events(self, squeeze: Callable) -> Events:
        timeline = self.problem.timeline
        kept = squeeze if self.every else (lambda array: None)
        return Events(
            time=timeline.times,
            fresh_noise=timeline.fresh_noise,
            sensors=timeline.sensors,
            records=timeline.records,
            predicted_mean=kept(self.predicted_mean),
            predicted_cov=kept(self.predicted_cov),
            filtered_mean=kept(self.filtered_mean),
            filtered_cov=kept(self.filtered_cov),
            cross_cov=kept(self.cross_cov),
            innovation=squeeze(self.innovation),
            innovation_cov=squeeze(self.innovation_cov),
            used=squeeze(self.used),
            rejected=squeeze(self.rejected),
            nis=squeeze(self.nis),
            dof=squeeze(self.used.sum(axis=-1)),
            log_likelihood=squeeze(self.log_likelihood),
        )

    def result(self, name: str, options: FilterOptions) -> FilterResult:
        """The filter's result.

        Parameters
        ----------
        name : str
            The filter's name (``"ekf"``, ``"iekf"``, ``"ukf"``).
        options : FilterOptions
            Its options, kept in the result.
        """
        problem = self.problem
        squeeze = _squeezer(self.batch)
        n = problem.system.state_size
        return FilterResult(
            name=name,
            scenario=problem.scenario,
            options=options,
            angle_states=tuple(problem.system.angle_states),
            t=problem.scenario.grid,
            x=squeeze(self.grid_mean[:, :, :n]),
            P=squeeze(self.grid_cov[:, :, :n, :n]),
            grid_events=problem.timeline.grid_events,
            events=self._events(squeeze),
            sqrt_fallbacks=squeeze(self.fallbacks),
        )


class MixtureRecorder(Recorder):
    """The mixtures of ``problem.mixture``'s components, formed event by event.

    Its own arrays are the mixtures' (one per run of the measurements); ``components``,
    when every event is stored (and the sums are not reduced), keeps the components' own
    run. Its gate decides for each mixture as a whole, with the weights it keeps, or, with
    ``options.clutter``, for each component.
    """

    def __init__(
        self, problem: Problem, options: FilterOptions, components: Recorder | None
    ) -> None:
        mixture = problem.mixture
        super().__init__(problem, options, mixture.runs, mixture.batch, keeps_cross=False)
        self.mixture = mixture
        self.components = components
        self.weights = MixtureWeights(mixture)
        self.clutter = None
        if options.clutter is None:
            inner = MixtureGate(problem.gate_threshold, self.weights)
        else:
            inner = ChiSquareGate(problem.gate_threshold)
            self.clutter = {name: float(np.log(value)) for name, value in options.clutter}
            missing = sorted(set(problem.timeline.sensors.ravel()) - {""} - set(self.clutter))
            if missing:
                raise ValueError(f"clutter has no density for the sensors {missing}")
        self.gate = reopening(inner, options)
        self.options = options
        self.history = np.zeros((mixture.runs, mixture.size, problem.timeline.records.shape[0]))
        #: Which of the prior's components each current one continues.
        self.identity = np.tile(np.arange(mixture.size), (mixture.runs, 1))
        self.angles = tuple(problem.system.angle_states)

    def fell_back(self, fallback: NDArray[np.bool_]) -> None:
        """Count the components' fallbacks, per mixture (and per component if kept)."""
        if self.components is not None:
            self.components.fell_back(fallback)
        self.fallbacks += self.weights.split(fallback).sum(axis=1)

    def predicted(self, j: int, prediction: Prediction) -> None:
        """Keep the components' prediction, and the mixtures' moments."""
        if self.components is not None:
            self.components.predicted(j, prediction)
        if self.every:
            split = self.weights.split
            mean, cov = merge(
                self.weights.normalised(), split(prediction.mean), split(prediction.cov),
                self.angles,
            )  # fmt: skip
            self.predicted_mean[:, j] = mean
            self.predicted_cov[:, j] = cov

    def updated(self, j: int, event: Event, correction: Correction) -> None:
        """Keep the components' update, the mixtures' innovations, and weigh the
        components with their densities of the samples (and of the clutter they
        rejected). A mixture uses the samples that all its components use, and rejects
        those that components of more than half its weight reject."""
        if self.components is not None:
            self.components.updated(j, event, correction)
        split = self.weights.split
        size = event.records.size
        predictive = self.weights.normalised()[:, :, None]
        used = split(correction.used).all(axis=1)
        innovation = np.where(used[:, None], split(correction.innovation), 0.0)
        mean = np.sum(predictive * innovation, axis=1)
        deviations = innovation - mean[:, None]
        spread = deviations[..., :, None] * deviations[..., None, :]
        cov = np.sum(predictive[..., None] * (split(correction.innovation_cov) + spread), axis=1)
        both = used[:, :, None] & used[:, None, :]
        cov = np.where(both, cov, 0.0)
        solvable = cov + np.where(used, 0.0, 1.0)[:, :, None] * np.eye(size)
        self.innovation[:, j, :size] = np.where(used, mean, np.nan)
        self.innovation_cov[:, j, :size, :size] = cov
        self.used[:, j, :size] = used
        rejecting = np.sum(predictive * split(correction.rejected), axis=1)
        self.rejected[:, j, :size] = rejecting > 0.5
        self.nis[:, j] = np.sum(mean * np.linalg.solve(solvable, mean[..., None])[..., 0], axis=1)
        log_likelihood = correction.log_likelihood
        if self.clutter is not None:
            log_likelihood = log_likelihood + clutter_log_likelihood(
                correction.rejected, event.sensors, self.clutter
            )
        self.log_likelihood[:, j] = log_sum_exp(
            self.weights.log_normalised() + split(log_likelihood), 1
        )[:, 0]
        self.weights.absorb(log_likelihood)

    def filtered(self, j: int, mean: NDArray, cov: NDArray) -> tuple[NDArray, NDArray]:
        """Keep the components' moments, the weights, and the mixtures' moments; after a
        grid step, reduce the sums if asked to. Returns the components the loop goes on
        with."""
        if self.components is not None:
            self.components.filtered(j, mean, cov)
        weights = self.weights.normalised()
        slots = np.zeros((self.mixture.runs, self.mixture.size + 1))  # the last: padding's
        np.put_along_axis(slots, self.identity, weights, axis=1)
        self.history[:, :, j] = slots[:, :-1]
        if self.every or self.grid_slot[j] >= 0:
            split = self.weights.split
            mixed_mean, mixed_cov = merge(weights, split(mean), split(cov), self.angles)
            super().filtered(j, mixed_mean, mixed_cov)
        if self.options.reduces and self.grid_slot[j] >= 0:
            return self._reduce(mean, cov)
        return mean, cov

    def _reduce(self, mean: NDArray, cov: NDArray) -> tuple[NDArray, NDArray]:
        """Prune and merge the sums (:func:`agv.filters.reduction.reduce`) and stack the
        components kept."""
        split, runs = self.weights.split, self.mixture.runs
        reduced = reduce(
            self.weights.log, split(mean), split(cov), prune=self.options.prune,
            merge=self.options.merge, angles=self.angles,
        )  # fmt: skip
        size = reduced.source.shape[1]
        rows = (np.arange(runs)[:, None] * self.weights.log.shape[1] + reduced.source).ravel()
        identity = np.take_along_axis(self.identity, reduced.source, axis=1)
        self.identity = np.where(np.isfinite(reduced.log_weights), identity, self.mixture.size)
        self.weights.log = reduced.log_weights
        self.values = self.values[rows]
        if isinstance(self.gate, ReopeningGate):
            self.gate.reorder(rows)
        return (
            reduced.means.reshape(runs * size, -1),
            reduced.covs.reshape(runs * size, *cov.shape[1:]),
        )

    def result(self, name: str, options: FilterOptions) -> FilterResult:
        """The mixtures' result, with the weights of the prior's components after every
        event (a merged component's weight is its heavier parent's, a pruned one's zero)
        and, when every event is stored and the sums are not reduced, the components' own
        run as a batch of runs x K."""
        components = None
        if self.components is not None:
            components = self.components.result(name, single_options(options, "all"))
        mixed = super().result(name, options)
        return replace(mixed, components=components, weights=_squeezer(self.batch)(self.history))
