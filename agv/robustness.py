"""What spoiled data do to the filters: rejected samples, and filters on spoiled batches.

* :func:`rejected_samples` says which samples a filter's gate refused, record by record;
* :func:`filter_spoiled` runs estimators on spoiled measurements (:mod:`agv.faults`) of a
  simulated batch (the truth stays the batch's), in worker processes, and keeps what a
  Monte Carlo evaluation needs with the rejected samples and the failures
  (:func:`agv.metrics.failures`): :func:`agv.montecarlo.monte_carlo` simulates its own
  measurements, so it cannot take spoiled ones, but the evaluation of a chunk of runs is
  the same (:func:`agv.montecarlo.evaluate`); :func:`filter_cases` does it for several
  spoiled copies of the batch at once, each estimator in one call over all its cases.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from agv._checks import positive_integer
from agv.filters.result import FilterResult
from agv.measurements import Measurements
from agv.montecarlo import Configuration, Outcome, evaluate, in_workers
from agv.scenario import Scenario

if TYPE_CHECKING:
    from agv.simulation import Batch

__all__ = ["filter_cases", "filter_spoiled", "rejected_samples"]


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


def filter_spoiled(
    batch: Batch,
    measurements: Measurements,
    configurations: Mapping[str, Configuration],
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
    configurations : mapping of str to agv.Configuration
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
    configurations: Mapping[str, Configuration],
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
    configurations : mapping of str to agv.Configuration
        The estimators, by name.
    workers : int
        Processes (forked) over which each estimator's runs are split.

    Returns
    -------
    dict of str to dict of str to Outcome
        Per case (in the order of ``cases``), per estimator (in the order the case names
        them). An outcome's ``seconds`` is its estimator's CPU time over all of its cases.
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
            outcomes[case][name] = whole.select(slice(start, end))
    return {case: {name: outcomes[case][name] for name in checked[case][2]} for case in cases}


def _filter_runs(
    scenario: Scenario,
    measurements: Measurements,
    x0: NDArray[np.float64],
    truth: NDArray[np.float64],
    configuration: Configuration,
    workers: int,
) -> Outcome:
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
    outcomes = in_workers(partial(_filter_piece, scenario, configuration), work, len(work))
    return Outcome.joined(outcomes)


def _filter_piece(scenario: Scenario, configuration: Configuration, piece: tuple) -> Outcome:
    """One estimator on one piece of the runs: (measurements, x0, truth)."""
    measurements, x0, truth = piece
    return evaluate({"": configuration}, scenario, measurements, x0, truth, checks=True)[""]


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
        if not isinstance(configuration, Configuration) or configuration.smooth:
            raise ValueError(f"configurations[{name!r}] must be a filter's Configuration")


def _check_stream(measurements: object) -> None:
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")
