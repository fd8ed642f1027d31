"""How good an estimate is: errors against the truth, RMSE, NEES, NIS, settling times,
and Monte Carlo evaluations of many runs (:func:`monte_carlo`).

Every function works on arrays with any leading axes (runs of a batch, configurations):
states ``(..., K, 6)`` on the scenario's grid, as :class:`agv.simulation.Run` and the
filters' results give them, so that an error is ``estimate - truth`` with no interpolation.
The two angles (heading and steering) are compared on the circle: their errors are
wrapped into ``[-pi, pi]``.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2
from tqdm import tqdm

from agv._checks import positive_integer
from agv.filters.gaussian import wrap
from agv.filters.result import FilterResult, SmootherResult
from agv.scenario import Scenario

if TYPE_CHECKING:
    from agv.simulation import Start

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


# Monte Carlo -------------------------------------------------------------------------


@dataclass(frozen=True)
class Configuration:
    """One estimator to evaluate: a filter, its settings, and whether to smooth it.

    Parameters
    ----------
    filter : {"ekf", "ukf"}
        :func:`agv.filters.ekf` or :func:`agv.filters.ukf`.
    settings : mapping
        Its keyword arguments (spell out every one that matters: the defaults may change).
    smooth : bool
        Evaluate the smoother of the filter (RTS or unscented RTS) instead of the filter.
    """

    filter: Literal["ekf", "ukf"]
    settings: Mapping[str, Any] = field(default_factory=dict)
    smooth: bool = False

    def __post_init__(self) -> None:
        if self.filter not in ("ekf", "ukf"):
            raise ValueError(f"filter must be 'ekf' or 'ukf', got {self.filter!r}")
        if not isinstance(self.settings, Mapping):
            raise TypeError("settings must be a mapping of keyword arguments")
        if "store" in self.settings:
            raise ValueError("settings: store is chosen by monte_carlo, leave it out")
        object.__setattr__(self, "settings", dict(self.settings))

    def estimator(self):
        """The filter function."""
        from agv import filters

        return filters.ekf if self.filter == "ekf" else filters.ukf

    def smoother(self):
        """The smoother of the filter."""
        from agv import filters

        return filters.rts if self.filter == "ekf" else filters.urts

    def key(self) -> tuple:
        """What identifies the filter run: configurations with equal keys share it."""
        return (self.filter, tuple(sorted((k, repr(v)) for k, v in self.settings.items())))


@dataclass(frozen=True, eq=False)
class MonteCarlo:
    """Every configuration's errors over the same runs, as arrays.

    Attributes
    ----------
    scenario : Scenario
    seed : int
        The seed the runs' seeds were spawned from (run ``i`` is
        ``SeedSequence(seed).spawn(runs)[i]``).
    start : {"fixed", "prior"}
        Where the runs started (:data:`agv.simulation.Start`).
    t : numpy.ndarray, shape (K + 1,)
    truth : numpy.ndarray, shape (N, K + 1, 6)
        The runs' true states.
    names : tuple of str
        The configurations, in order.
    errors : dict of str to numpy.ndarray, shape (N, K + 1, 6)
        Estimate minus truth, angles wrapped.
    variances : dict of str to numpy.ndarray, shape (N, K + 1, 6)
        The diagonals of the estimators' covariances.
    nees : dict of str to numpy.ndarray, shape (N, K + 1)
    nis : dict of str to numpy.ndarray or None, shape (N, J)
        The NIS of each update (None for a smoother).
    dof : dict of str to numpy.ndarray or None, shape (N, J)
        Its degrees of freedom (the samples used).
    event_time : dict of str to numpy.ndarray or None, shape (J,)
        When each update was, s.
    seconds : dict of str to float
        CPU time of the estimator per run (the truth not included).
    truth_seconds : float
        CPU time of the truth per run.
    """

    scenario: Scenario
    seed: int
    start: str
    t: NDArray[np.float64]
    truth: NDArray[np.float64]
    names: tuple[str, ...]
    errors: dict[str, NDArray[np.float64]]
    variances: dict[str, NDArray[np.float64]]
    nees: dict[str, NDArray[np.float64]]
    nis: dict[str, NDArray[np.float64] | None]
    dof: dict[str, NDArray[np.int64] | None]
    event_time: dict[str, NDArray[np.float64] | None]
    seconds: dict[str, float]
    truth_seconds: float

    @property
    def runs(self) -> int:
        """``N``, the number of runs."""
        return int(self.truth.shape[0])

    def rmse(self, name: str) -> NDArray[np.float64]:
        """RMSE over the runs at each time, shape (K + 1, 6)."""
        return rmse(self.errors[name], axis=0)

    def rmse_band(self, name: str, probability: float = 0.95) -> NDArray[np.float64]:
        """Confidence band of the RMSE at each time, shape (K + 1, 6, 2).

        If the errors are zero-mean Gaussian, ``N MSE / sigma^2`` is chi-square with ``N``
        degrees of freedom, which bounds the true RMS error ``sigma`` given the measured
        ``MSE``: ``sqrt(N MSE / chi2.ppf((1 +- p) / 2, N))``.
        """
        mse = self.rmse(name) ** 2
        tails = chi2.ppf([(1 + probability) / 2, (1 - probability) / 2], self.runs)
        return np.sqrt(self.runs * mse[..., None] / tails)

    def average_nees(self, name: str) -> NDArray[np.float64]:
        """The NEES averaged over the runs at each time, shape (K + 1,)."""
        return self.nees[name].mean(axis=0)

    def nees_band(self, probability: float = 0.95) -> NDArray[np.float64]:
        """The band of :meth:`average_nees` for a consistent estimator, shape (2,)."""
        return chi2_band(self.truth.shape[-1], self.runs, probability)

    def nees_inside(self, name: str, after: float = 0.0, probability: float = 0.95) -> float:
        """Fraction of the grid times from ``after`` on with the averaged NEES in its band."""
        lower, upper = self.nees_band(probability)
        average = self.average_nees(name)[self.t >= after]
        return float(np.mean((average >= lower) & (average <= upper)))

    def average_nis(self, name: str) -> tuple[NDArray, NDArray, NDArray]:
        """The NIS averaged over the runs at each update with samples, its band, and when.

        Returns
        -------
        time : numpy.ndarray, shape (J',)
        average : numpy.ndarray, shape (J',)
            The runs' mean NIS (each run's own degrees of freedom may differ when a sample
            is missing in some runs; the band uses their sum).
        band : numpy.ndarray, shape (J', 2)
            ``chi2.ppf([0.025, 0.975], sum of the dof) / N``.
        """
        if self.nis[name] is None:
            raise ValueError(f"{name!r} is a smoother: it has no innovations")
        dof = self.dof[name]
        has = dof.sum(axis=0) > 0
        total = dof[:, has].sum(axis=0)
        lower = chi2.ppf(0.025, total) / self.runs
        upper = chi2.ppf(0.975, total) / self.runs
        average = self.nis[name][:, has].mean(axis=0)
        return self.event_time[name][has], average, np.stack([lower, upper], axis=-1)

    def nis_inside(self, name: str) -> float:
        """Fraction of the updates with the averaged NIS in its 95% band."""
        _, average, band = self.average_nis(name)
        return float(np.mean((average >= band[:, 0]) & (average <= band[:, 1])))

    def normalised_errors(self, name: str) -> NDArray[np.float64]:
        """Each state's mean of ``e_i^2 / P_ii`` over the runs, shape (K + 1, 6): 1 for a
        consistent estimator, above 1 where it is over-confident about that state."""
        return np.mean(self.errors[name] ** 2 / self.variances[name], axis=0)


def monte_carlo(
    scenario: Scenario,
    configurations: Mapping[str, Configuration],
    runs: int,
    seed: int,
    *,
    start: Start = "fixed",
    chunk: int = 500,
    workers: int = 1,
    progress: bool = True,
) -> MonteCarlo:
    """Simulate ``runs`` runs and evaluate every configuration on the same runs.

    The runs are simulated and filtered ``chunk`` at a time, so that memory stays bounded
    whatever ``runs`` is; only the errors, the covariances' diagonals, the NEES and the
    NIS are kept. Run ``i``'s seed is ``SeedSequence(seed).spawn(runs)[i]`` whatever the
    chunk, so the result does not depend on ``chunk``.

    Parameters
    ----------
    scenario : Scenario
    configurations : mapping of str to Configuration
        The estimators, by name.
    runs : int
        ``N``.
    seed : int
        Seed of everything random.
    start : {"fixed", "prior"}
        Where the runs start (:data:`agv.simulation.Start`).
    chunk : int
        Runs simulated and filtered at once.
    workers : int
        Processes that work on the chunks in parallel (forked from this one); 1 works in
        this process.
    progress : bool
        A progress bar over the chunks (tqdm; ``TQDM_DISABLE=1`` turns it off).

    Returns
    -------
    MonteCarlo
    """
    if not isinstance(configurations, Mapping) or not configurations:
        raise ValueError("configurations must be a non-empty mapping of names to Configuration")
    for name, configuration in configurations.items():
        if not isinstance(configuration, Configuration):
            raise TypeError(f"configurations[{name!r}] must be a Configuration")
    for label, value in (("runs", runs), ("chunk", chunk), ("workers", workers)):
        positive_integer(value, label)
    seeds = np.random.SeedSequence(seed).spawn(int(runs))
    names = tuple(configurations)
    chunks = [seeds[first : first + chunk] for first in range(0, int(runs), int(chunk))]
    work = partial(_evaluate_chunk, scenario, dict(configurations), start)
    bar = partial(tqdm, total=len(chunks), desc="Monte Carlo", unit="chunk")
    bar = partial(bar, disable=None if progress else True)
    if workers == 1:
        outcomes = list(bar(map(work, chunks)))
    else:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(int(workers), mp_context=context) as pool:
            outcomes = list(bar(pool.map(work, chunks)))

    def joined(name: str, key: str) -> NDArray | None:
        pieces = [outcome["summaries"][name][key] for outcome in outcomes]
        return None if pieces[0] is None else np.concatenate(pieces)

    return MonteCarlo(
        scenario=scenario,
        seed=int(seed),
        start=start,
        t=scenario.grid,
        truth=np.concatenate([outcome["truth"] for outcome in outcomes]),
        names=names,
        errors={name: joined(name, "errors") for name in names},
        variances={name: joined(name, "variances") for name in names},
        nees={name: joined(name, "nees") for name in names},
        nis={name: joined(name, "nis") for name in names},
        dof={name: joined(name, "dof") for name in names},
        event_time={name: outcomes[0]["summaries"][name]["event_time"] for name in names},
        seconds={
            name: sum(outcome["seconds"][name] for outcome in outcomes) / runs for name in names
        },
        truth_seconds=sum(outcome["truth_seconds"] for outcome in outcomes) / runs,
    )


def _evaluate_chunk(
    scenario: Scenario,
    configurations: dict[str, Configuration],
    start: Start,
    seeds: list[np.random.SeedSequence],
) -> dict:
    """Simulate one chunk of runs and evaluate every configuration on it.

    Configurations that differ only in smoothing share their filter run. The CPU time of
    a shared filter run is counted in full for each configuration that uses it.
    """
    from agv.simulation import simulate_batch

    clock = time.process_time()
    batch = simulate_batch(scenario, seeds, start=start, progress=False)
    truth_seconds = time.process_time() - clock
    groups: dict[tuple, list[str]] = {}
    for name, configuration in configurations.items():
        groups.setdefault(configuration.key(), []).append(name)
    summaries, seconds = {}, {}
    for names in groups.values():
        # One filter run per group, dropped before the next group's: memory is one group's.
        first = configurations[names[0]]
        store = "smoother" if any(configurations[name].smooth for name in names) else "grid"
        clock = time.process_time()
        filtered = first.estimator()(
            batch.measurements, batch.scenario, batch.x0_estimate, store=store, **first.settings
        )
        cost = time.process_time() - clock
        for name in names:
            result, extra = filtered, 0.0
            if configurations[name].smooth:
                clock = time.process_time()
                result = configurations[name].smoother()(filtered)
                extra = time.process_time() - clock
            seconds[name] = cost + extra
            summaries[name] = _summary(result, batch.x)
            del result
        del filtered
    return {
        "truth": batch.x,
        "summaries": summaries,
        "seconds": seconds,
        "truth_seconds": truth_seconds,
    }


def _summary(result: FilterResult | SmootherResult, truth: NDArray) -> dict:
    """What a Monte Carlo keeps of one chunk's result."""
    error, values = estimation_errors(result, truth)
    events = result.events if isinstance(result, FilterResult) else None
    return {
        "errors": error,
        "variances": np.diagonal(result.P, axis1=-2, axis2=-1).copy(),
        "nees": values,
        "nis": None if events is None else events.nis,
        "dof": None if events is None else events.dof,
        "event_time": None if events is None else events.time,
    }
