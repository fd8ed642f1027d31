"""Bad data on purpose: spoil a run's (or a batch's) measurements, and count what breaks.

Three kinds of fault, each a pure function that returns new :class:`~agv.measurements.Measurements`
with the same times and sensors and changes nothing but the samples it says it changes:

* :func:`outliers`: a fraction of the samples of given sensors replaced by spurious values,
  off by a random amount of a few metres (a lidar return reflected off a shelf);
* :func:`dropouts`: a fraction of the samples of given sensors missing (NaN), at random;
* :func:`outage`: every sample of given sensors missing over a time window.

The random ones draw from a :class:`numpy.random.Generator` that the caller passes, so the
same generator state spoils the same samples. In a batch each run is spoiled on its own
(different samples), with the same fraction. Which samples a fault changed is
:func:`changed`; :func:`failures` counts, run by run, the estimates of a filter that are
not numbers and the covariances that are not positive definite; :func:`rejected_samples`
says which samples a filter's gate refused, record by record.

:func:`filter_spoiled` runs estimators on spoiled measurements of a simulated batch (the
truth stays the batch's), in worker processes, and keeps what a Monte Carlo evaluation
needs: :func:`agv.evaluation.monte_carlo` simulates its own measurements, so it cannot
take spoiled ones.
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
from agv._checks import real
from agv.filters.result import FilterResult, SmootherResult
from agv.filters.timeline import build_timeline
from agv.measurements import Measurements

if TYPE_CHECKING:
    from agv.simulation import Batch

#: Spurious offsets of :func:`outliers` by default: between 1 and 5 m, either sign.
OFFSET = (1.0, 5.0)


def outliers(
    measurements: Measurements,
    rng: np.random.Generator,
    *,
    sensors: Collection[str],
    fraction: float,
    offset: tuple[float, float] = OFFSET,
) -> Measurements:
    """Replace a fraction of the samples of some sensors by spurious values.

    In each run and for each sensor named, exactly ``round(fraction * m)`` of its ``m``
    present (not NaN) samples are chosen uniformly without replacement, and each chosen
    value ``z`` becomes ``z + s a`` with a sign ``s = +/-1`` of equal probability and a
    size ``a`` uniform in ``offset``. Nothing else changes.

    Parameters
    ----------
    measurements : Measurements
        One run or a batch.
    rng : numpy.random.Generator
        Source of every draw.
    sensors : collection of str
        The sensors to spoil, each present in ``measurements`` (e.g. ``("x", "d_a")``).
    fraction : float
        In [0, 1].
    offset : (float, float)
        Smallest and largest size of the spurious offset, ``0 <= low <= high``, in the
        sensors' units (metres for the lidar).

    Returns
    -------
    Measurements

    Raises
    ------
    TypeError
        If ``measurements`` is not a Measurements or ``rng`` not a Generator.
    ValueError
        If ``sensors``, ``fraction`` or ``offset`` is not as described; the message names it.
    """
    _check_stream(measurements, rng)
    sensors = _sensors(measurements, sensors)
    fraction = _fraction(fraction)
    low, high = _offset(offset)
    values = _runs_first(measurements)
    chosen = _choose(measurements, values, sensors, fraction, rng)
    sizes = rng.uniform(low, high, size=values.shape)
    signs = np.where(rng.random(values.shape) < 0.5, -1.0, 1.0)
    values = np.where(chosen, values + signs * sizes, values)
    return _with_values(measurements, values)


def dropouts(
    measurements: Measurements,
    rng: np.random.Generator,
    *,
    fraction: float,
    sensors: Collection[str] | None = None,
) -> Measurements:
    """Make a fraction of the samples of some sensors missing (NaN), at random.

    In each run and for each sensor, exactly ``round(fraction * m)`` of its ``m`` present
    samples are chosen uniformly without replacement and set to NaN, which the filters
    skip. Nothing else changes.

    Parameters
    ----------
    measurements : Measurements
        One run or a batch.
    rng : numpy.random.Generator
    fraction : float
        In [0, 1].
    sensors : collection of str, optional
        The sensors to spoil, each present in ``measurements``; all of them by default.

    Returns
    -------
    Measurements

    Raises
    ------
    TypeError
        If ``measurements`` is not a Measurements or ``rng`` not a Generator.
    ValueError
        If ``sensors`` or ``fraction`` is not as described; the message names it.
    """
    _check_stream(measurements, rng)
    if sensors is None:
        sensors = measurements.sensor_names
    sensors = _sensors(measurements, sensors)
    values = _runs_first(measurements)
    chosen = _choose(measurements, values, sensors, _fraction(fraction), rng)
    return _with_values(measurements, np.where(chosen, np.nan, values))


def outage(
    measurements: Measurements, *, sensors: Collection[str], start: float, end: float
) -> Measurements:
    """Make every sample of some sensors missing (NaN) over ``start <= t < end``.

    Parameters
    ----------
    measurements : Measurements
        One run or a batch (every run loses the same samples).
    sensors : collection of str
        The sensors that go silent, each present in ``measurements``.
    start, end : float
        The window, s; finite, ``start < end``.

    Returns
    -------
    Measurements

    Raises
    ------
    TypeError
        If ``measurements`` is not a Measurements, or ``start`` or ``end`` not a number.
    ValueError
        If ``sensors`` is not as described or the window is empty or not finite.
    """
    _check_stream(measurements)
    sensors = _sensors(measurements, sensors)
    start, end = real(start, "start"), real(end, "end")
    if not start < end:
        raise ValueError(f"start must be before end, got start={start}, end={end}")
    inside = (measurements.times >= start) & (measurements.times < end)
    silent = inside & np.isin(measurements.sensors, sensors)
    return _with_values(measurements, np.where(silent, np.nan, _runs_first(measurements)))


def changed(before: Measurements, after: Measurements) -> NDArray[np.bool_]:
    """Which samples differ between two streams of the same records.

    A sample counts as changed if its value differs, or if it is missing in one stream
    and not in the other; two NaNs are equal.

    Returns
    -------
    numpy.ndarray of bool, the shape of ``before.values``

    Raises
    ------
    ValueError
        If the two do not have the same times, sensors and shape of values.
    """
    for name, stream in (("before", before), ("after", after)):
        if not isinstance(stream, Measurements):
            raise TypeError(f"{name} must be a Measurements, got {type(stream).__name__}")
    same = (
        np.array_equal(before.times, after.times)
        and np.array_equal(before.sensors, after.sensors)
        and before.values.shape == after.values.shape
    )
    if not same:
        raise ValueError("before and after must have the same times, sensors and runs")
    a, b = before.values, after.values
    return ~((a == b) | (np.isnan(a) & np.isnan(b)))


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
    timeline = build_timeline(result.scenario, measurements, result.settings["timing"])
    if len(timeline.events) != result.events.time.size:
        raise ValueError("result must be the filter's result on these measurements")
    events = np.asarray(result.events.rejected)
    rejected = np.zeros((*events.shape[:-2], len(measurements)), dtype=bool)
    for j, event in enumerate(timeline.events):
        rejected[..., event.records] = events[..., j, : event.records.size]
    return rejected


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
        A batch of as many runs as ``batch``, on its sample times: its measurements,
        spoiled (:func:`outliers`, :func:`dropouts`, :func:`outage`) or not.
    configurations : mapping of str to agv.evaluation.Configuration
        The filters, by name (filters only: ``smooth`` must be False).
    x0 : numpy.ndarray, shape (N, 6), optional
        Initial means (a wrong start); ``batch.x0_estimate`` by default.
    workers : int
        Processes (forked) over which the runs are split; 1 works in this process.

    Returns
    -------
    dict of str to Outcome
        In the order of ``configurations``.
    """
    from agv.simulation import Batch

    if not isinstance(batch, Batch):
        raise TypeError(f"batch must be a simulated Batch, got {type(batch).__name__}")
    _check_stream(measurements)
    if measurements.runs != batch.runs or not np.array_equal(
        measurements.times, batch.measurements.times
    ):
        raise ValueError("measurements must be a batch of the same runs and sample times as batch")
    if not isinstance(configurations, Mapping) or not configurations:
        raise ValueError("configurations must be a non-empty mapping of names to Configuration")
    for name, configuration in configurations.items():
        if not isinstance(configuration, evaluation.Configuration) or configuration.smooth:
            raise ValueError(f"configurations[{name!r}] must be a filter's Configuration")
    x0 = batch.x0_estimate if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != batch.x0_estimate.shape:
        raise ValueError(f"x0 must have shape {batch.x0_estimate.shape}, got {x0.shape}")
    if isinstance(workers, bool) or not isinstance(workers, int | np.integer) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    pieces = np.array_split(np.arange(batch.runs), min(int(workers), batch.runs))
    work = [
        (
            Measurements(measurements.times, measurements.sensors, measurements.values[runs]),
            x0[runs],
            batch.x[runs],
        )
        for runs in pieces
    ]
    run = partial(_filter_piece, batch.scenario, dict(configurations))
    if len(work) == 1:
        outcomes = [run(work[0])]
    else:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(len(work), mp_context=context) as pool:
            outcomes = list(pool.map(run, work))
    return {
        name: Outcome(
            errors=np.concatenate([o[name].errors for o in outcomes]),
            variances=np.concatenate([o[name].variances for o in outcomes]),
            nees=np.concatenate([o[name].nees for o in outcomes]),
            rejected=np.concatenate([o[name].rejected for o in outcomes]),
            failures=Failures(
                nan=np.concatenate([o[name].failures.nan for o in outcomes]),
                not_positive_definite=np.concatenate(
                    [o[name].failures.not_positive_definite for o in outcomes]
                ),
            ),
            seconds=max(o[name].seconds for o in outcomes),
        )
        for name in configurations
    }


def _filter_piece(scenario, configurations, piece) -> dict[str, Outcome]:
    """Every configuration on one piece of the runs: (measurements, x0, truth)."""
    measurements, x0, truth = piece
    outcomes = {}
    for name, configuration in configurations.items():
        clock = time.perf_counter()
        result = configuration.estimator()(
            measurements, scenario, x0, store="grid", **configuration.settings
        )
        seconds = time.perf_counter() - clock
        error, nees = evaluation.estimation_errors(result, truth)
        outcomes[name] = Outcome(
            errors=error,
            variances=np.diagonal(result.P, axis1=-2, axis2=-1).copy(),
            nees=nees,
            rejected=rejected_samples(result, measurements),
            failures=failures(result),
            seconds=seconds,
        )
        del result
    return outcomes


# Checks and helpers --------------------------------------------------------------------


def _check_stream(measurements: object, rng: object = None) -> None:
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"rng must be a numpy.random.Generator (numpy.random.default_rng(seed)), got "
            f"{type(rng).__name__}"
        )


def _sensors(measurements: Measurements, sensors: object) -> tuple[str, ...]:
    """The named sensors, checked (a non-empty collection of names, each present in the
    stream), in the stream's canonical order."""
    if isinstance(sensors, str) or not isinstance(sensors, Collection) or not sensors:
        raise ValueError(f"sensors must be a non-empty collection of names, got {sensors!r}")
    missing = sorted(set(sensors) - set(measurements.sensor_names))
    if missing:
        raise ValueError(
            f"sensors must be among the stream's {measurements.sensor_names}, got {missing}"
        )
    return tuple(name for name in measurements.sensor_names if name in set(sensors))


def _fraction(fraction: object) -> float:
    value = real(fraction, "fraction")
    if not 0 <= value <= 1:
        raise ValueError(f"fraction must be in [0, 1], got {value}")
    return value


def _offset(offset: object) -> tuple[float, float]:
    try:
        low, high = offset  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"offset must be a pair (low, high), got {offset!r}") from None
    low, high = real(low, "offset low"), real(high, "offset high")
    if not 0 <= low <= high:
        raise ValueError(f"offset must have 0 <= low <= high, got ({low}, {high})")
    return low, high


def _runs_first(measurements: Measurements) -> NDArray[np.float64]:
    """The values with a runs axis in front, a copy."""
    return np.array(measurements.values, dtype=float).reshape(-1, len(measurements))


def _with_values(measurements: Measurements, values: NDArray[np.float64]) -> Measurements:
    shape = measurements.values.shape
    return Measurements(measurements.times, measurements.sensors, values.reshape(shape))


def _choose(
    measurements: Measurements,
    values: NDArray[np.float64],
    sensors: tuple[str, ...],
    fraction: float,
    rng: np.random.Generator,
) -> NDArray[np.bool_]:
    """Per run and per sensor, ``round(fraction * m)`` of its ``m`` present samples,
    uniformly without replacement: those that rank first in a random ordering of them."""
    keys = rng.random(values.shape)
    keys[np.isnan(values)] = np.inf  # missing samples rank last and are never chosen
    chosen = np.zeros(values.shape, dtype=bool)
    for name in sensors:
        columns = np.flatnonzero(measurements.sensors == name)
        counts = np.rint(fraction * np.isfinite(keys[:, columns]).sum(axis=1)).astype(int)
        ranks = np.argsort(np.argsort(keys[:, columns], axis=1), axis=1)
        chosen[:, columns] = ranks < counts[:, None]
    return chosen
