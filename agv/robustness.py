"""What spoiled data do to the filters: failures counted, rejected samples, spoiled batches.

* :func:`failures` counts, run by run, the estimates of a filter that are not numbers and
  the covariances that are not positive definite;
* :func:`rejected_samples` says which samples a filter's gate refused, record by record;
* :func:`filter_spoiled` runs estimators on spoiled measurements (:mod:`agv.faults`) of a
  simulated batch (the truth stays the batch's), in worker processes, and keeps what a
  Monte Carlo evaluation needs: :func:`agv.evaluation.monte_carlo` simulates its own
  measurements, so it cannot take spoiled ones; :func:`filter_cases` does it for several
  spoiled copies of the batch at once, each estimator in one call over all its cases.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Collection, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from agv import evaluation
from agv._checks import positive_integer
from agv.filters.result import FilterResult, SmootherResult
from agv.measurements import Measurements

if TYPE_CHECKING:
    from agv.simulation import Batch

__all__ = ["Failures", "Outcome", "failures", "filter_cases", "filter_spoiled", "rejected_samples"]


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


def rejected_samples(result: FilterResult, measurements: Measurements) -> NDArray[np.bool_]:
    """Which samples of the stream a filter's gate rejected, record by record.

    Parameters
    ----------
    result : FilterResult
        A filter's result on ``measurements`` (any ``store``).
    measurements : Measurements
        The stream it filtered.

    Returns
    -------
    numpy.ndarray of bool, the shape of ``measurements.values``
    """
    if not isinstance(result, FilterResult):
        raise TypeError(f"result must be a FilterResult, got {type(result).__name__}")
    _check_stream(measurements)
    events = result.events
    present = events.records >= 0
    if int(present.sum()) != len(measurements) or not np.array_equal(
        events.sensors[present], measurements.sensors[events.records[present]]
    ):
        raise ValueError("result must be the filter's result on these measurements")
    return events.by_record(np.asarray(events.rejected))


@dataclass(frozen=True, eq=False)
class Outcome:
    """One estimator's run over a batch of (spoiled) measurements.

    Attributes
    ----------
    errors : numpy.ndarray, shape (N, K + 1, 6)
        Estimate minus truth on the grid, angles wrapped.
    variances : numpy.ndarray, shape (N, K + 1, 6)
        The diagonals of the estimator's covariances.
    nees : numpy.ndarray, shape (N, K + 1)
    rejected : numpy.ndarray of bool, shape (N, n)
        The samples its gate rejected (:func:`rejected_samples`).
    failures : Failures
        NaN estimates and covariances that are not positive definite, per run.
    seconds : float
        Wall-clock time of the filter over the whole batch, s.
    """

    errors: NDArray[np.float64]
    variances: NDArray[np.float64]
    nees: NDArray[np.float64]
    rejected: NDArray[np.bool_]
    failures: Failures
    seconds: float


def filter_spoiled(
    batch: Batch,
    measurements: Measurements,
    configurations: Mapping[str, evaluation.Configuration],
    *,
    x0: NDArray[np.float64] | None = None,
    workers: int = 1,
) -> dict[str, Outcome]:
    """Run estimators on measurements of a batch's runs and compare them with its truth.

    Parameters
    ----------
    batch : Batch
        The simulated runs: their truths, and their initial estimates by default.
    measurements : Measurements
        A batch of the first runs of ``batch`` (all of them, or fewer), on its sample
        times: their measurements, spoiled (:func:`agv.faults.outliers`,
        :func:`~agv.faults.dropouts`, :func:`~agv.faults.outage`) or not.
    configurations : mapping of str to agv.evaluation.Configuration
        The filters, by name (filters only: ``smooth`` must be False).
    x0 : numpy.ndarray, shape (runs, 6), optional
        Initial means of those runs (a wrong start); ``batch.x0_estimate`` by default.
    workers : int
        Processes (forked) over which the runs are split; 1 works in this process.

    Returns
    -------
    dict of str to Outcome
        In the order of ``configurations``.
    """
    _check_batch(batch)
    x0 = _checked_case(batch, measurements, x0)
    _check_configurations(configurations)
    positive_integer(workers, "workers")
    return {
        name: _filter_runs(
            batch.scenario, measurements, x0, batch.x[: len(x0)], configuration, workers
        )
        for name, configuration in configurations.items()
    }


def filter_cases(
    batch: Batch,
    cases: Mapping[str, tuple[Measurements, NDArray[np.float64] | None, Collection[str]]],
    configurations: Mapping[str, evaluation.Configuration],
    *,
    workers: int = 1,
) -> dict[str, dict[str, Outcome]]:
    """:func:`filter_spoiled` for several cases, each estimator once over all of its cases.

    The runs of every case an estimator is named in are stacked into one batch and filtered
    in one call: a filter's cost per call is mostly its loop over the grid, which a larger
    batch shares. The outcomes are the same as those of one :func:`filter_spoiled` per case.

    Parameters
    ----------
    batch : Batch
        The simulated runs: their truths, and their initial estimates by default.
    cases : mapping of str to (Measurements, numpy.ndarray or None, collection of str)
        For each case, by name: its measurements (as for :func:`filter_spoiled`: of the
        batch's first runs, all or fewer), its initial means (None: ``batch.x0_estimate``)
        and the names of the estimators run on it.
    configurations : mapping of str to agv.evaluation.Configuration
        The estimators, by name.
    workers : int
        Processes (forked) over which each estimator's runs are split.

    Returns
    -------
    dict of str to dict of str to Outcome
        Per case (in the order of ``cases``), per estimator (in the order the case names
        them). An outcome's ``seconds`` is that of the call over all of its estimator's cases.
    """
    _check_batch(batch)
    _check_configurations(configurations)
    positive_integer(workers, "workers")
    if not isinstance(cases, Mapping) or not cases:
        raise ValueError("cases must be a non-empty mapping of names to (measurements, x0, names)")
    checked = {}
    for case, entry in cases.items():
        try:
            measurements, x0, names = entry
        except (TypeError, ValueError):
            raise ValueError(f"cases[{case!r}] must be (measurements, x0, names)") from None
        unknown = sorted(set(names) - set(configurations))
        if isinstance(names, str) or not names or unknown:
            raise ValueError(
                f"cases[{case!r}] must name estimators of configurations, got {names!r}"
            )
        checked[case] = (measurements, _checked_case(batch, measurements, x0), tuple(names))
    outcomes: dict[str, dict[str, Outcome]] = {case: {} for case in cases}
    for name, configuration in configurations.items():
        mine = [case for case, (_, _, names) in checked.items() if name in names]
        if not mine:
            continue
        values = np.concatenate([checked[case][0].values for case in mine])
        stacked = Measurements(batch.measurements.times, batch.measurements.sensors, values)
        x0 = np.concatenate([checked[case][1] for case in mine])
        truth = np.concatenate([batch.x[: len(checked[case][1])] for case in mine])
        whole = _filter_runs(batch.scenario, stacked, x0, truth, configuration, workers)
        ends = np.cumsum([len(checked[case][1]) for case in mine])
        for case, start, end in zip(mine, np.concatenate([[0], ends[:-1]]), ends, strict=True):
            outcomes[case][name] = _select(whole, slice(start, end))
    return {case: {name: outcomes[case][name] for name in checked[case][2]} for case in cases}


def _filter_runs(scenario, measurements, x0, truth, configuration, workers) -> Outcome:
    """One estimator over runs (measurements, x0, truth), split over worker processes."""
    pieces = np.array_split(np.arange(x0.shape[0]), min(int(workers), x0.shape[0]))
    work = [
        (
            Measurements(measurements.times, measurements.sensors, measurements.values[runs]),
            x0[runs],
            truth[runs],
        )
        for runs in pieces
    ]
    run = partial(_filter_piece, scenario, configuration)
    if len(work) == 1:
        outcomes = [run(work[0])]
    else:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(len(work), mp_context=context) as pool:
            outcomes = list(pool.map(run, work))
    return Outcome(
        errors=np.concatenate([o.errors for o in outcomes]),
        variances=np.concatenate([o.variances for o in outcomes]),
        nees=np.concatenate([o.nees for o in outcomes]),
        rejected=np.concatenate([o.rejected for o in outcomes]),
        failures=Failures(
            nan=np.concatenate([o.failures.nan for o in outcomes]),
            not_positive_definite=np.concatenate(
                [o.failures.not_positive_definite for o in outcomes]
            ),
        ),
        seconds=max(o.seconds for o in outcomes),
    )


def _select(outcome: Outcome, runs: slice) -> Outcome:
    """The outcome of some of its runs."""
    return Outcome(
        errors=outcome.errors[runs],
        variances=outcome.variances[runs],
        nees=outcome.nees[runs],
        rejected=outcome.rejected[runs],
        failures=Failures(
            nan=outcome.failures.nan[runs],
            not_positive_definite=outcome.failures.not_positive_definite[runs],
        ),
        seconds=outcome.seconds,
    )


def _filter_piece(scenario, configuration, piece) -> Outcome:
    """One estimator on one piece of the runs: (measurements, x0, truth)."""
    measurements, x0, truth = piece
    clock = time.perf_counter()
    result = configuration.estimator()(
        measurements, scenario, x0, store="grid", **configuration.settings
    )
    seconds = time.perf_counter() - clock
    error, nees = evaluation.estimation_errors(result, truth)
    return Outcome(
        errors=error,
        variances=np.diagonal(result.P, axis1=-2, axis2=-1).copy(),
        nees=nees,
        rejected=rejected_samples(result, measurements),
        failures=failures(result),
        seconds=seconds,
    )


def _check_batch(batch: object) -> None:
    from agv.simulation import Batch

    if not isinstance(batch, Batch):
        raise TypeError(f"batch must be a simulated Batch, got {type(batch).__name__}")


def _checked_case(batch, measurements, x0) -> NDArray[np.float64]:
    """The initial means of a case, checked with its measurements against the batch."""
    _check_stream(measurements)
    runs = measurements.runs
    if (
        runs is None
        or runs > batch.runs
        or not np.array_equal(measurements.times, batch.measurements.times)
    ):
        raise ValueError(
            "measurements must be a batch of the first runs of batch, on its sample times"
        )
    x0 = batch.x0_estimate[:runs] if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (runs, 6):
        raise ValueError(f"x0 must have shape {(runs, 6)}, got {x0.shape}")
    return x0


def _check_configurations(configurations: object) -> None:
    if not isinstance(configurations, Mapping) or not configurations:
        raise ValueError("configurations must be a non-empty mapping of names to Configuration")
    for name, configuration in configurations.items():
        if not isinstance(configuration, evaluation.Configuration) or configuration.smooth:
            raise ValueError(f"configurations[{name!r}] must be a filter's Configuration")


def _check_stream(measurements: object) -> None:
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")
