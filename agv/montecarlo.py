"""Monte Carlo evaluations: estimators over many runs, kept as arrays run by run.

* :class:`Configuration`: one estimator to evaluate, a filter with its settings and
  whether to smooth it;
* :func:`evaluate`: every configuration on one chunk of runs, given their measurements
  and truths, each summarised as an :class:`Outcome` (errors, variances, NEES, NIS, and
  on request the samples the gate rejected and what broke); configurations that differ
  only in smoothing share their filter run;
* :func:`in_workers`: a function over chunks, in forked worker processes;
* :func:`monte_carlo`: simulate runs chunk by chunk and evaluate every configuration on
  the same runs (a :class:`MonteCarlo`). :mod:`agv.robustness` evaluates on spoiled
  measurements with the same :func:`evaluate` and :func:`in_workers`.
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2
from tqdm import tqdm

from agv._checks import positive_integer
from agv.filters.result import FilterResult, SmootherResult
from agv.measurements import Measurements
from agv.metrics import Failures, chi2_band, estimation_errors, failures, rmse
from agv.scenario import Scenario

if TYPE_CHECKING:
    from agv.simulation import Start

Chunk = TypeVar("Chunk")
Out = TypeVar("Out")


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
class Outcome:
    """One estimator over a set of runs: what an evaluation keeps of its result.

    Attributes
    ----------
    errors : numpy.ndarray, shape (N, K + 1, n)
        Estimate minus truth on the grid, angles wrapped.
    variances : numpy.ndarray, shape (N, K + 1, n)
        The diagonals of the estimator's covariances.
    nees : numpy.ndarray, shape (N, K + 1)
    nis : numpy.ndarray or None, shape (N, J)
        The NIS of each update (None for a smoother).
    dof : numpy.ndarray or None, shape (N, J)
        Its degrees of freedom (the samples used).
    event_time : numpy.ndarray or None, shape (J,)
        When each update was, s.
    rejected : numpy.ndarray of bool or None, shape (N, n_samples)
        The samples its gate rejected, record by record (when asked, for a filter).
    failures : Failures or None
        NaN estimates and covariances that are not positive definite, per run (when asked).
    seconds : float
        CPU time of the estimator over these runs, s (a filter run that configurations
        share is counted in full for each).
    """

    errors: NDArray[np.float64]
    variances: NDArray[np.float64]
    nees: NDArray[np.float64]
    nis: NDArray[np.float64] | None
    dof: NDArray[np.int64] | None
    event_time: NDArray[np.float64] | None
    rejected: NDArray[np.bool_] | None
    failures: Failures | None
    seconds: float

    @classmethod
    def of(
        cls,
        result: FilterResult | SmootherResult,
        truth: NDArray[np.float64],
        seconds: float,
        *,
        checks: bool = False,
    ) -> Outcome:
        """The outcome of one result against the truth; with ``checks``, also the rejected
        samples (of a filter) and the failures."""
        error, nees = estimation_errors(result, truth)
        events = result.events if isinstance(result, FilterResult) else None
        return cls(
            errors=error,
            variances=np.diagonal(result.P, axis1=-2, axis2=-1).copy(),
            nees=nees,
            nis=None if events is None else events.nis,
            dof=None if events is None else events.dof,
            event_time=None if events is None else events.time,
            rejected=events.by_record(events.rejected) if checks and events else None,
            failures=failures(result) if checks else None,
            seconds=seconds,
        )

    @classmethod
    def joined(cls, outcomes: Sequence[Outcome]) -> Outcome:
        """The outcomes of consecutive sets of runs as one; their seconds add up."""

        def join(get: Callable[[Outcome], Any]) -> Any:
            parts = [get(outcome) for outcome in outcomes]
            return None if parts[0] is None else np.concatenate(parts)

        first = outcomes[0]
        counted = None
        if first.failures is not None:
            counted = Failures(
                nan=join(lambda o: o.failures.nan),
                not_positive_definite=join(lambda o: o.failures.not_positive_definite),
            )
        return cls(
            errors=join(lambda o: o.errors),
            variances=join(lambda o: o.variances),
            nees=join(lambda o: o.nees),
            nis=join(lambda o: o.nis),
            dof=join(lambda o: o.dof),
            event_time=first.event_time,
            rejected=join(lambda o: o.rejected),
            failures=counted,
            seconds=sum(outcome.seconds for outcome in outcomes),
        )

    def select(self, runs: slice) -> Outcome:
        """The outcome of some of its runs (``seconds`` stays the whole set's)."""

        def part(array: NDArray | None) -> NDArray | None:
            return None if array is None else array[runs]

        counted = None
        if self.failures is not None:
            counted = Failures(
                nan=self.failures.nan[runs],
                not_positive_definite=self.failures.not_positive_definite[runs],
            )
        return Outcome(
            errors=self.errors[runs],
            variances=self.variances[runs],
            nees=self.nees[runs],
            nis=part(self.nis),
            dof=part(self.dof),
            event_time=self.event_time,
            rejected=part(self.rejected),
            failures=counted,
            seconds=self.seconds,
        )


def evaluate(
    configurations: Mapping[str, Configuration],
    scenario: Scenario,
    measurements: Measurements,
    x0: NDArray[np.float64],
    truth: NDArray[np.float64],
    *,
    checks: bool = False,
) -> dict[str, Outcome]:
    """Every configuration on one chunk of runs: filter (and smooth), then summarise.

    Configurations that differ only in smoothing share their filter run, which keeps only
    what is needed (``store="grid"`` unless one of them smooths); one filter run is
    dropped before the next is made, so that memory is one run's.

    Parameters
    ----------
    configurations : mapping of str to Configuration
    scenario : Scenario
    measurements : Measurements
        A batch of the runs' samples.
    x0 : numpy.ndarray, shape (N, n)
        Their initial means.
    truth : numpy.ndarray, shape (N, K + 1, n)
        Their true states on the grid.
    checks : bool
        Also keep the rejected samples and count the failures (:meth:`Outcome.of`).

    Returns
    -------
    dict of str to Outcome
        In the order of ``configurations``.
    """
    groups: dict[tuple, list[str]] = {}
    for name, configuration in configurations.items():
        groups.setdefault(configuration.key(), []).append(name)
    outcomes = {}
    for names in groups.values():
        first = configurations[names[0]]
        store = "smoother" if any(configurations[name].smooth for name in names) else "grid"
        clock = time.process_time()
        filtered = first.estimator()(measurements, scenario, x0, store=store, **first.settings)
        cost = time.process_time() - clock
        for name in names:
            result, extra = filtered, 0.0
            if configurations[name].smooth:
                clock = time.process_time()
                result = configurations[name].smoother()(filtered)
                extra = time.process_time() - clock
            outcomes[name] = Outcome.of(result, truth, cost + extra, checks=checks)
            del result
        del filtered
    return {name: outcomes[name] for name in configurations}


def in_workers(
    function: Callable[[Chunk], Out],
    chunks: Sequence[Chunk],
    workers: int,
    progress: Callable[[Iterable[Out]], Iterable[Out]] | None = None,
) -> list[Out]:
    """``function`` of every chunk, in order: in this process (``workers=1``), or in a pool
    of ``workers`` processes forked from this one; ``progress`` wraps the results as they
    come (a tqdm bar)."""
    wrap = progress or (lambda results: results)
    if workers == 1 or len(chunks) == 1:
        return list(wrap(map(function, chunks)))
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(min(workers, len(chunks)), mp_context=context) as pool:
        return list(wrap(pool.map(function, chunks)))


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
        """RMSE over the runs at each time, shape (K + 1, n)."""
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
        return np.mean(self.run_normalised_errors(name), axis=0)

    def run_normalised_errors(self, name: str) -> NDArray[np.float64]:
        """Each run's ``e_i^2 / P_ii`` at each time, shape (N, K + 1, 6)."""
        return self.errors[name] ** 2 / self.variances[name]

    def run_nees(
        self, name: str, after: float = 0.0, before: float | None = None
    ) -> NDArray[np.float64]:
        """Each run's NEES per degree of freedom, ``NEES / n``, averaged over the grid
        times from ``after`` on (and before ``before``), shape (N,): 1 in expectation for a
        consistent estimator."""
        when = self.times_between(after, before)
        return self.nees[name][:, when].mean(axis=1) / self.truth.shape[-1]

    def run_nis(
        self, name: str, after: float = 0.0, before: float | None = None
    ) -> NDArray[np.float64]:
        """Each run's NIS per sample over the updates from ``after`` on (and before
        ``before``), shape (N,): the sum of its NIS over the sum of their degrees of
        freedom, 1 in expectation for a consistent filter."""
        if self.nis[name] is None:
            raise ValueError(f"{name!r} is a smoother: it has no innovations")
        time = self.event_time[name]
        when = (time >= after) & (time < (np.inf if before is None else before))
        used = self.dof[name][:, when].sum(axis=1)
        if not np.all(used > 0):
            raise ValueError(f"some run has no samples between {after} s and {before} s")
        return self.nis[name][:, when].sum(axis=1) / used

    def times_between(self, after: float, before: float | None = None) -> NDArray[np.bool_]:
        """The grid times from ``after`` on and before ``before`` (if given), as a mask; a
        ``ValueError`` if there is none."""
        when = (self.t >= after) & (self.t < (np.inf if before is None else before))
        if not when.any():
            raise ValueError(f"no grid time from {after} s on and before {before} s")
        return when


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
    bar = partial(tqdm, total=len(chunks), desc="Monte Carlo", unit="chunk")
    bar = partial(bar, disable=None if progress else True)
    work = partial(_simulated_chunk, scenario, dict(configurations), start)
    done = in_workers(work, chunks, int(workers), bar)
    outcomes = {name: Outcome.joined([chunk[1][name] for chunk in done]) for name in names}
    return MonteCarlo(
        scenario=scenario,
        seed=int(seed),
        start=start,
        t=scenario.grid,
        truth=np.concatenate([chunk[0] for chunk in done]),
        names=names,
        errors={name: outcomes[name].errors for name in names},
        variances={name: outcomes[name].variances for name in names},
        nees={name: outcomes[name].nees for name in names},
        nis={name: outcomes[name].nis for name in names},
        dof={name: outcomes[name].dof for name in names},
        event_time={name: outcomes[name].event_time for name in names},
        seconds={name: outcomes[name].seconds / runs for name in names},
        truth_seconds=sum(chunk[2] for chunk in done) / runs,
    )


def _simulated_chunk(
    scenario: Scenario,
    configurations: dict[str, Configuration],
    start: Start,
    seeds: list[np.random.SeedSequence],
) -> tuple[NDArray[np.float64], dict[str, Outcome], float]:
    """Simulate one chunk of runs and evaluate every configuration on it: the truth, the
    outcomes, and the CPU seconds of the truth."""
    from agv.simulation import simulate_batch

    clock = time.process_time()
    batch = simulate_batch(scenario, seeds, start=start, progress=False)
    truth_seconds = time.process_time() - clock
    outcomes = evaluate(
        configurations, batch.scenario, batch.measurements, batch.x0_estimate, batch.x
    )
    return batch.x, outcomes, truth_seconds
