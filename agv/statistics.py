"""Statistics that measure a filter over Monte Carlo runs, with their uncertainty.

A Monte Carlo study gives, for each run, a few numbers: the run's NEES averaged over some
times, each state's ``e^2 / P`` averaged over a window, its RMSE. The runs are independent;
the times within a run are not. So every interval here resamples, or averages over, whole
runs, never single times, and keeps whatever correlation a run has over time.

* :func:`bootstrap_mean` is the mean over the runs with a bootstrap interval that resamples
  runs with replacement, for any shape of per-run values: one number per run, one per time,
  one per window and state. The interval is the studentized one (bootstrap-t; Efron and
  Tibshirani 1993, ch. 12), whose coverage error falls as ``1/N``, faster than the
  percentile interval's on skewed values; a state's ``e^2 / P`` is skewed, chi-square with
  one degree of freedom for a consistent filter.
* :func:`mean_interval` is the same mean with Student's t interval from the sample variance
  of the runs: it asks only that the mean over the runs be nearly normal, not that each
  run's value be chi-square, as the band of :func:`agv.evaluation.chi2_band` does (a
  Gaussian sum's errors are not Gaussian, nor are those of a filter that is wrong).
* :func:`median_interval` is the median over runs with its distribution-free interval
  between two order statistics, for values whose mean a few runs decide (a filter that
  loses some runs).
* :func:`window_means` averages each run's values over windows of time, the unit in which
  a filter's consistency is judged state by state.
* :func:`paired_comparison` compares two estimators over the same runs: the mean of the
  runs' differences with a t interval, a bootstrap interval and both p-values, and their
  median with its distribution-free interval, the sign test and the Wilcoxon signed-rank
  test. Paired, because the runs' spread is shared and cancels in a difference.
* :func:`p_below` asks whether one estimate lies below another when each has its own
  standard error (a mean squared error over runs and a bound estimated from other
  truths): Welch's t of their difference, one-sided.

Every random draw comes from ``numpy.random.default_rng(seed)``: the same seed gives the
same interval.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from agv._checks import count, real

#: Bootstrap resamples by default: 50 fall beyond each end of a 95 % interval.
RESAMPLES = 2000
#: Coverage of the intervals by default.
PROBABILITY = 0.95
#: Resamples whose means are formed at once (bounds the memory of a large study).
_BLOCK = 500
#: Tolerance on times (s) when they are sorted into windows: far below any grid step.
_EPS = 1e-9

__all__ = [
    "PROBABILITY",
    "RESAMPLES",
    "Interval",
    "PairedComparison",
    "bootstrap_mean",
    "mean_interval",
    "median_interval",
    "p_below",
    "paired_comparison",
    "window_means",
]


@dataclass(frozen=True)
class Interval:
    """A statistic over the runs with a two-sided confidence interval.

    Attributes
    ----------
    value : numpy.ndarray
        The statistic on the runs themselves (the shape of one run's values).
    low, high : numpy.ndarray
        The interval's ends, same shape.
    probability : float
        Its nominal coverage.
    runs : int
        The number of runs it comes from.
    """

    value: NDArray[np.float64]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    probability: float
    runs: int

    def within(self, low: float, high: float) -> NDArray[np.bool_]:
        """Whether the whole interval lies inside ``[low, high]``, entry by entry."""
        return (self.low >= low) & (self.high <= high)

    def covers(self, value: ArrayLike) -> NDArray[np.bool_]:
        """Whether ``value`` lies inside the interval, entry by entry."""
        return (self.low <= value) & (value <= self.high)


def _probability(probability: object) -> float:
    value = real(probability, "probability")
    if not 0 < value < 1:
        raise ValueError(f"probability must be in (0, 1), got {value}")
    return value


def _runs_first(values: ArrayLike, name: str = "values") -> NDArray[np.float64]:
    """``values`` as a float array whose first axis is at least two runs, all finite."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of real numbers") from error
    if array.ndim < 1 or array.shape[0] < 2:
        raise ValueError(f"{name} must have at least two runs along its first axis")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return array


def bootstrap_mean(
    values: ArrayLike,
    *,
    probability: float = PROBABILITY,
    resamples: int = RESAMPLES,
    seed: int | np.random.SeedSequence = 0,
) -> Interval:
    """The mean over runs, with its studentized bootstrap interval.

    Each resample draws ``N`` runs with replacement from the ``N`` runs; its mean ``m*``
    and standard error ``se*`` give ``t* = (m* - m) / se*``, with ``m`` the runs' mean. The
    interval is ``[m - t*_hi se, m - t*_lo se]``, with ``se`` the runs' standard error and
    ``t*_lo, t*_hi`` the quantiles of ``t*`` that leave ``(1 - probability) / 2`` in each
    tail. A run is drawn whole, with all its times and states, so the interval keeps the
    correlation between them, and one draw serves every entry.

    Parameters
    ----------
    values : array_like, shape (N, ...)
        One value, or one array of values, per run; the runs along the first axis.
    probability : float
        Coverage, in (0, 1).
    resamples : int
        Bootstrap resamples.
    seed : int or numpy.random.SeedSequence
        Seed of the resampling.

    Returns
    -------
    Interval
        Shape ``values.shape[1:]``.

    Raises
    ------
    TypeError, ValueError
        If ``values`` is not an array of finite numbers with at least two runs, or an
        argument is out of range; the message names it.
    """
    array = _runs_first(values)
    probability = _probability(probability)
    resamples = count(resamples, "resamples")
    runs = array.shape[0]
    flat = array.reshape(runs, -1)
    low, high = _studentized_interval(flat, _studentized(flat, resamples, seed), probability)
    shape = array.shape[1:]
    return Interval(
        value=flat.mean(axis=0).reshape(shape),
        low=low.reshape(shape),
        high=high.reshape(shape),
        probability=probability,
        runs=runs,
    )


def _studentized_interval(
    flat: NDArray[np.float64], t_star: NDArray[np.float64], probability: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``[m - t*_hi se, m - t*_lo se]`` of each column of ``flat``."""
    mean, error = flat.mean(axis=0), _standard_error(flat)
    t_low, t_high = np.quantile(t_star, [(1 - probability) / 2, (1 + probability) / 2], axis=0)
    return mean - t_high * error, mean - t_low * error


def _standard_error(flat: NDArray[np.float64]) -> NDArray[np.float64]:
    """The standard error of the mean of each column of ``flat`` (runs along the rows)."""
    return flat.std(axis=0, ddof=1) / np.sqrt(flat.shape[0])


def _studentized(
    flat: NDArray[np.float64], resamples: int, seed: int | np.random.SeedSequence
) -> NDArray[np.float64]:
    """``t* = (m* - m) / se*`` of ``resamples`` bootstrap resamples of the runs (rows) of
    ``flat``, shape (resamples, columns); 0 where a resample has no spread.

    A resample is ``N`` runs drawn uniformly with replacement, held as how often each run
    was drawn, so that its mean and second moment are two matrix products with the counts.
    """
    runs = flat.shape[0]
    mean = flat.mean(axis=0)
    rng = np.random.default_rng(seed)
    t_star = np.empty((resamples, flat.shape[1]))
    for first in range(0, resamples, _BLOCK):
        size = min(_BLOCK, resamples - first)
        drawn = rng.integers(0, runs, size=(size, runs)) + runs * np.arange(size)[:, None]
        counts = np.bincount(drawn.ravel(), minlength=size * runs).reshape(size, runs)
        means = counts @ flat / runs
        spread = np.maximum(counts @ flat**2 / runs - means**2, 0.0)
        error = np.sqrt(spread / (runs - 1))  # the resample's std (ddof=1) over sqrt(N)
        deviation = means - mean
        t_star[first : first + size] = np.divide(
            deviation, error, out=np.zeros_like(deviation), where=error > 0
        )
    return t_star


def mean_interval(values: ArrayLike, *, probability: float = PROBABILITY) -> Interval:
    """The mean over runs, with Student's t interval from the runs' sample variance.

    ``mean +/- t_(N-1) s / sqrt(N)``, with ``s`` the sample standard deviation of the runs'
    values: exact if they are normal, and by the central limit theorem close for a mean of
    many runs whatever their distribution, which is why it serves where the chi-square
    band does not (a Gaussian sum, a filter whose errors are not Gaussian).

    Parameters
    ----------
    values : array_like, shape (N, ...)
        One value, or one array of values, per run.
    probability : float
        Coverage, in (0, 1).

    Returns
    -------
    Interval
        Shape ``values.shape[1:]``.
    """
    array = _runs_first(values)
    probability = _probability(probability)
    runs = array.shape[0]
    mean = array.mean(axis=0)
    half = stats.t.ppf((1 + probability) / 2, runs - 1) * array.std(axis=0, ddof=1)
    half = half / np.sqrt(runs)
    return Interval(
        value=mean, low=mean - half, high=mean + half, probability=probability, runs=runs
    )


def _finite(value: ArrayLike, name: str, smallest: float = -np.inf) -> NDArray[np.float64]:
    """``value`` as a float array of finite entries, none below ``smallest``."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of real numbers") from error
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    if np.any(array < smallest):
        raise ValueError(f"{name} must be at least {smallest:g}")
    return array


def p_below(
    value: ArrayLike,
    error: ArrayLike,
    degrees: ArrayLike,
    reference: ArrayLike,
    reference_error: ArrayLike,
    reference_degrees: ArrayLike,
) -> NDArray[np.float64]:
    """The one-sided p-value that ``value`` lies below ``reference`` by more than chance.

    Two independent estimates, each with its standard error and the degrees of freedom of
    that error (``N - 1`` for a mean over ``N`` runs, ``G - 1`` for an error from the spread
    of ``G`` groups): Welch's test of the null hypothesis that the first's expectation is at
    least the second's. The statistic is ``t = (value - reference) / s`` with the two
    errors combined, ``s = sqrt(error^2 + reference_error^2)``, and its degrees of freedom
    are Welch and Satterthwaite's,
    ``s^4 / (error^4 / degrees + reference_error^4 / reference_degrees)``; the p-value is
    Student's distribution function at ``t``. A small p-value says that ``value`` is
    below ``reference`` by more than both errors allow. Where both errors are 0 it is 0 if
    ``value < reference`` and 1 otherwise. The arguments broadcast against each other.

    Parameters
    ----------
    value, reference : array_like
        The two estimates.
    error, reference_error : array_like
        Their standard errors, at least 0.
    degrees, reference_degrees : array_like
        The degrees of freedom of each error, at least 1.

    Returns
    -------
    numpy.ndarray
        The p-values, in [0, 1].

    Raises
    ------
    TypeError, ValueError
        If an argument is not finite numbers, an error is negative or a number of degrees
        of freedom below 1; the message names it.
    """
    difference = _finite(value, "value") - _finite(reference, "reference")
    variance = _finite(error, "error", 0.0) ** 2
    reference_variance = _finite(reference_error, "reference_error", 0.0) ** 2
    degrees = _finite(degrees, "degrees", 1.0)
    reference_degrees = _finite(reference_degrees, "reference_degrees", 1.0)
    total = variance + reference_variance
    spread = variance**2 / degrees + reference_variance**2 / reference_degrees
    known = total > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(known, difference / np.sqrt(total), 0.0)
        welch = np.where(known, total**2 / spread, 1.0)
    return np.where(known, stats.t.cdf(t, welch), (difference >= 0).astype(float))


def median_interval(values: ArrayLike, *, probability: float = PROBABILITY) -> Interval:
    """The median over runs, with its distribution-free interval.

    The interval is ``[x_(k), x_(N+1-k)]``, two order statistics of the runs' values whose
    ranks ``Bin(N, 1/2)`` puts ``(1 - probability) / 2`` below and above; its coverage is
    at least ``probability`` whatever the values' distribution (infinite ends if ``N`` is
    too small for any).

    Parameters
    ----------
    values : array_like, shape (N,)
        One value per run.
    probability : float
        Coverage, in (0, 1).

    Returns
    -------
    Interval
    """
    array = _runs_first(values)
    if array.ndim != 1:
        raise ValueError(f"values must be one value per run, got shape {array.shape}")
    probability = _probability(probability)
    low, high = _median_interval(array, probability)
    return Interval(
        value=np.asarray(np.median(array)),
        low=np.asarray(low),
        high=np.asarray(high),
        probability=probability,
        runs=array.size,
    )


def window_means(
    values: ArrayLike, t: ArrayLike, *, start: float, width: float, stop: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each run's values averaged over consecutive windows of time.

    The windows are ``[start + i width, start + (i + 1) width)``, as many whole ones as fit
    before ``stop`` (the last time by default; a window that ends at it includes it).

    Parameters
    ----------
    values : array_like, shape (N, K, ...)
        Per run and time (for example each state's ``e^2 / P``).
    t : array_like, shape (K,)
        The times, increasing.
    start, width : float
        The first window's start and every window's length, s.
    stop : float, optional
        Where the last window may end at the latest.

    Returns
    -------
    edges : numpy.ndarray, shape (W + 1,)
        The windows' ends.
    means : numpy.ndarray, shape (N, W, ...)
        Each run's average over each window.
    """
    array = np.asarray(values, dtype=float)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or array.ndim < 2 or array.shape[1] != t.size:
        raise ValueError(f"values must have shape (N, {t.size}, ...), got {array.shape}")
    width = real(width, "width")
    if width <= 0:
        raise ValueError(f"width must be positive, got {width}")
    start = real(start, "start")
    stop = float(t[-1]) if stop is None else real(stop, "stop")
    windows = int(np.floor((stop - start) / width + _EPS))
    if windows < 1:
        raise ValueError(f"no window of {width} s fits between start={start} and stop={stop}")
    edges = start + width * np.arange(windows + 1)
    means = []
    for low, high in itertools.pairwise(edges):
        closed = bool(np.isclose(high, stop))
        inside = (t >= low - _EPS) & ((t <= high + _EPS) if closed else (t < high - _EPS))
        if not inside.any():
            raise ValueError(f"the window [{low}, {high}) holds no time of t")
        means.append(array[:, inside].mean(axis=1))
    return edges, np.stack(means, axis=1)


@dataclass(frozen=True)
class PairedComparison:
    """Two estimators compared over the same runs: ``a - b`` run by run.

    A negative difference of errors means that ``a`` is the better.

    Attributes
    ----------
    runs : int
    probability : float
        Coverage of every interval.
    mean : float
        The mean of the differences.
    mean_low, mean_high : float
        Its t interval (from the differences' sample variance).
    mean_p : float
        The paired t test's two-sided p-value for a mean difference of zero.
    bootstrap_low, bootstrap_high : float
        The mean's studentized bootstrap interval (:func:`bootstrap_mean`).
    bootstrap_p : float
        The bootstrap-t test's two-sided p-value: the share of the resamples' ``t*``
        (centred on the observed mean) at least as far from zero as the observed
        ``t = mean / se``.
    median : float
        The median of the differences.
    median_low, median_high : float
        Its distribution-free interval: the order statistics whose ranks the binomial
        distribution of ``Bin(N, 1/2)`` puts ``(1 - probability) / 2`` into each tail
        (coverage at least ``probability``).
    sign_p : float
        The sign test's two-sided p-value for a median difference of zero (ties dropped).
    wilcoxon_p : float
        The Wilcoxon signed-rank test's two-sided p-value: for differences symmetric about
        zero (ties dropped).
    a_better : int
        The runs in which ``a`` is below ``b``.
    """

    runs: int
    probability: float
    mean: float
    mean_low: float
    mean_high: float
    mean_p: float
    bootstrap_low: float
    bootstrap_high: float
    bootstrap_p: float
    median: float
    median_low: float
    median_high: float
    sign_p: float
    wilcoxon_p: float
    a_better: int


def paired_comparison(
    a: ArrayLike,
    b: ArrayLike,
    *,
    probability: float = PROBABILITY,
    resamples: int = RESAMPLES,
    seed: int | np.random.SeedSequence = 0,
) -> PairedComparison:
    """Compare two estimators' values (for example each run's RMSE) over the same runs.

    Parameters
    ----------
    a, b : array_like, shape (N,)
        The two estimators' values, run by run (run ``i`` of ``a`` and of ``b`` filtered
        the same data).
    probability : float
        Coverage of the intervals.
    resamples : int
        Bootstrap resamples.
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap.

    Returns
    -------
    PairedComparison

    Raises
    ------
    TypeError, ValueError
        If ``a`` and ``b`` are not finite arrays of one value per run, of the same length
        (at least two), or an argument is out of range.
    """
    a, b = _runs_first(a, "a"), _runs_first(b, "b")
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(f"a and b must be one value per run each, got {a.shape} and {b.shape}")
    probability = _probability(probability)
    difference = a - b
    runs = difference.size
    t_test = stats.ttest_1samp(difference, 0.0)
    t_low, t_high = t_test.confidence_interval(probability)
    column = difference[:, None]
    t_star = _studentized(column, resamples, seed)
    boot_low, boot_high = _studentized_interval(column, t_star, probability)
    # The bootstrap-t test: the resamples' t* as far from 0 as the observed mean / se.
    error = _standard_error(column)[0]
    observed = difference.mean() / error if error > 0 else np.inf * (difference.mean() != 0)
    far = int(np.sum(np.abs(t_star) >= abs(observed)))
    median_low, median_high = _median_interval(difference, probability)
    nonzero = difference[difference != 0]
    positive = int(np.sum(nonzero > 0))
    sign_p = stats.binomtest(positive, nonzero.size, 0.5).pvalue if nonzero.size else 1.0
    wilcoxon_p = stats.wilcoxon(nonzero).pvalue if nonzero.size else 1.0
    return PairedComparison(
        runs=runs,
        probability=probability,
        mean=float(difference.mean()),
        mean_low=float(t_low),
        mean_high=float(t_high),
        mean_p=float(t_test.pvalue),
        bootstrap_low=float(boot_low[0]),
        bootstrap_high=float(boot_high[0]),
        bootstrap_p=float((far + 1) / (resamples + 1)),
        median=float(np.median(difference)),
        median_low=median_low,
        median_high=median_high,
        sign_p=float(sign_p),
        wilcoxon_p=float(wilcoxon_p),
        a_better=int(np.sum(difference < 0)),
    )


def _median_interval(values: NDArray[np.float64], probability: float) -> tuple[float, float]:
    """The order statistics ``(x_(k), x_(N+1-k))`` that cover the median with probability
    at least ``probability``: ``k - 1`` is the largest count with
    ``P(Bin(N, 1/2) <= k - 1) <= (1 - probability) / 2``; infinite if there is none."""
    runs = values.size
    tail = (1 - probability) / 2
    below = int(stats.binom.ppf(tail, runs, 0.5))
    if stats.binom.cdf(below, runs, 0.5) > tail:
        below -= 1
    if below < 0:
        return -np.inf, np.inf
    ordered = np.sort(values)
    return float(ordered[below]), float(ordered[runs - 1 - below])
