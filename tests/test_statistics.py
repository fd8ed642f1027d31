"""The statistics that measure a filter: their intervals cover what they claim to.

The calibration runs the whole pipeline (simulation, filter, errors, NEES, intervals) on a
linear-Gaussian case whose every draw comes from the filter's own model, so that the
filter is the exact posterior and a consistent filter's NEES / n and e^2 / P have mean 1
exactly. Over many independent experiments of a few dozen runs each, a 95 % interval must
cover 1 in 95 % of them, within the Monte Carlo error of the count; a filter that believes
its sensors twice as precise as they are must be caught.
"""

import numpy as np
import pytest
from linear_reference import linear_case, prior_ensemble
from scipy import stats

from agv import evaluation, filters, statistics
from agv.scenario import Scenario, Sensor

EXPERIMENTS, RUNS = 200, 60


def _coverage_bounds(fractions):
    """The mean of per-experiment coverages and three standard errors of it."""
    fractions = np.asarray(fractions, dtype=float)
    return fractions.mean(), 3 * fractions.std(ddof=1) / np.sqrt(fractions.size)


@pytest.fixture(scope="module")
def null_runs():
    """NEES / n per run and e^2 / P per run, window and state, of the exact filter and of
    one that takes its sensors' variances for half what they are; experiments first."""
    system, scenario, layout, _ = linear_case()
    truth, measurements = prior_ensemble(system, scenario, layout, EXPERIMENTS * RUNS, seed=11)
    halved = tuple(Sensor(s.name, s.period, s.variance / 2) for s in scenario.sensors)
    overconfident = Scenario(
        "halved", "the sensors' variances halved", scenario.duration, scenario.inputs,
        scenario.input_noise_cov, halved, scenario.x0, scenario.P0,
    )  # fmt: skip
    outcome = {}
    for label, model in (("exact", scenario), ("overconfident", overconfident)):
        result = filters.ekf(
            measurements, model, scenario.x0, system=system, store="grid", **filters.PLAIN
        )
        error = result.x - truth  # no angles in the linear system: nothing to wrap
        nees = evaluation.nees(error, result.P).mean(axis=1) / 6
        ratio = evaluation.normalised_errors(error, result.P)
        _, windows = statistics.window_means(ratio, scenario.grid, start=0.0, width=0.3)
        outcome[label] = (
            nees.reshape(EXPERIMENTS, RUNS),
            windows.reshape(EXPERIMENTS, RUNS, *windows.shape[1:]),
        )
    return outcome


def test_the_exact_filter_is_exact_on_average(null_runs):
    nees, windows = null_runs["exact"]
    # 12000 runs: the mean of NEES / n is 1 within a few of its standard errors.
    assert abs(nees.mean() - 1) < 4 * nees.std() / np.sqrt(nees.size)
    assert windows.shape[2:] == (2, 6)


def test_the_nees_interval_covers_one_as_often_as_it_says(null_runs):
    nees, _ = null_runs["exact"]
    bootstrap = [statistics.bootstrap_mean(n, seed=e).covers(1.0) for e, n in enumerate(nees)]
    student = [statistics.mean_interval(n).covers(1.0) for n in nees]
    for covered in (bootstrap, student):
        mean, margin = _coverage_bounds(covered)
        assert abs(mean - 0.95) < margin


def test_each_states_window_interval_covers_one_as_often_as_it_says(null_runs):
    """e^2 / P is chi-square with one degree of freedom, skewed: the studentized bootstrap
    keeps its coverage where a percentile interval of the resampled means falls short."""
    _, windows = null_runs["exact"]
    covered = [
        statistics.bootstrap_mean(w, seed=e).covers(1.0).mean() for e, w in enumerate(windows)
    ]
    mean, margin = _coverage_bounds(covered)
    assert abs(mean - 0.95) < margin


def test_an_overconfident_filter_is_caught(null_runs):
    nees, windows = null_runs["overconfident"]
    above = [statistics.bootstrap_mean(n, seed=e).low > 1.0 for e, n in enumerate(nees)]
    assert np.mean(above) > 0.95
    # Window by window, some state is caught in nearly every experiment, and no state is
    # called cautious more often than the 2.5 % a state with a ratio of 1 would be.
    intervals = [statistics.bootstrap_mean(w, seed=e) for e, w in enumerate(windows)]
    assert np.mean([interval.low.max() > 1.0 for interval in intervals]) > 0.9
    assert np.mean([interval.high < 1.0 for interval in intervals], axis=0).max() < 0.025


def test_a_run_is_resampled_whole():
    """Columns that are the same in every run get the same interval: one resampling of the
    runs serves every time and state, so a run's correlation over time is kept."""
    rng = np.random.default_rng(0)
    per_run = rng.exponential(size=(50, 1))
    values = np.repeat(per_run, 4, axis=1) * np.array([1.0, 1.0, 2.0, 2.0])
    interval = statistics.bootstrap_mean(values, seed=1)
    assert interval.low[0] == interval.low[1]
    assert interval.low[2] == pytest.approx(2 * interval.low[0], rel=1e-12)
    assert interval.high[3] == pytest.approx(2 * interval.high[1], rel=1e-12)


def test_the_bootstrap_agrees_with_students_t_on_normal_values():
    values = np.random.default_rng(3).normal(2.0, 1.5, size=400)
    bootstrap = statistics.bootstrap_mean(values, seed=4)
    student = statistics.mean_interval(values)
    error = values.std(ddof=1) / np.sqrt(values.size)
    assert bootstrap.value == pytest.approx(values.mean())
    assert abs(bootstrap.low - student.low) < 0.2 * error
    assert abs(bootstrap.high - student.high) < 0.2 * error
    assert student.high - student.low == pytest.approx(
        2 * stats.t.ppf(0.975, 399) * error, rel=1e-12
    )


def test_the_bootstrap_leans_with_the_skew():
    """For right-skewed values the interval reaches further above the mean than below."""
    values = np.random.default_rng(5).chisquare(1, size=200)
    interval = statistics.bootstrap_mean(values, seed=6)
    assert interval.high - interval.value > interval.value - interval.low


def test_the_same_seed_gives_the_same_interval():
    values = np.random.default_rng(7).exponential(size=(30, 3))
    first = statistics.bootstrap_mean(values, seed=8)
    again = statistics.bootstrap_mean(values, seed=8)
    other = statistics.bootstrap_mean(values, seed=9)
    np.testing.assert_array_equal(first.low, again.low)
    np.testing.assert_array_equal(first.high, again.high)
    assert not np.array_equal(first.low, other.low)
    a, b = values[:, 0], values[:, 1]
    assert statistics.paired_comparison(a, b, seed=8) == statistics.paired_comparison(a, b, seed=8)


def test_the_median_interval_covers_the_median_as_often_as_it_says():
    # 4000 samples of 25 exponential values (skewed), median log 2: coverage at least 95 %,
    # and not far above it (the binomial ranks give 95.7 % for N = 25).
    draws = np.random.default_rng(3).exponential(size=(4000, 25))
    covered = [statistics.median_interval(draw).covers(np.log(2)) for draw in draws]
    assert 0.945 <= np.mean(covered) <= 0.975
    interval = statistics.median_interval([3.0, 1.0, 2.0, 5.0, 4.0, 100.0, 0.0, 7.0, 6.0])
    assert float(interval.value) == 4.0 and interval.runs == 9
    assert (float(interval.low), float(interval.high)) == (1.0, 7.0)  # ranks 2 and 8 of 9
    assert np.isinf(statistics.median_interval([1.0, 2.0]).high)  # two runs cannot give 95 %


def test_window_means_average_each_window_and_keep_the_last_time():
    t = np.arange(0.0, 3.01, 0.5)  # 0, 0.5, ..., 3.0
    values = np.arange(2 * t.size, dtype=float).reshape(2, t.size)
    edges, means = statistics.window_means(values, t, start=1.0, width=1.0)
    np.testing.assert_allclose(edges, [1.0, 2.0, 3.0])
    # [1, 2) holds 1.0 and 1.5; [2, 3] holds 2.0, 2.5 and the last time, 3.0.
    np.testing.assert_allclose(means[0], [np.mean(values[0, 2:4]), np.mean(values[0, 4:7])])
    with pytest.raises(ValueError, match="width"):
        statistics.window_means(values, t, start=1.0, width=0.0)
    with pytest.raises(ValueError, match="values"):
        statistics.window_means(values[:, :3], t, start=1.0, width=1.0)
    with pytest.raises(ValueError, match="no window"):
        statistics.window_means(values, t, start=2.5, width=1.0)


def test_a_paired_comparison_agrees_with_scipy():
    rng = np.random.default_rng(10)
    a = rng.gamma(2.0, size=80)
    b = a + rng.normal(0.3, 1.0, size=80)
    result = statistics.paired_comparison(a, b, seed=1)
    difference = a - b
    assert result.mean == pytest.approx(difference.mean())
    assert result.mean_p == pytest.approx(stats.ttest_rel(a, b).pvalue, rel=1e-12)
    assert result.wilcoxon_p == pytest.approx(stats.wilcoxon(a, b).pvalue, rel=1e-12)
    below = int(np.sum(difference < 0))
    assert result.a_better == below
    assert result.sign_p == pytest.approx(stats.binomtest(80 - below, 80).pvalue, rel=1e-12)
    assert result.median == pytest.approx(np.median(difference))
    # n = 80: P(Bin(80, 1/2) <= 30) = 0.0165 <= 0.025 < P(<= 31) = 0.0283, so the order
    # statistics 31 and 50 (1-based) bound the median with probability 1 - 2 (0.0165).
    ordered = np.sort(difference)
    assert (result.median_low, result.median_high) == (ordered[30], ordered[49])
    assert result.mean_low < result.mean < result.mean_high
    assert result.bootstrap_low < result.mean < result.bootstrap_high


def test_paired_tests_hold_their_level_and_find_a_real_difference():
    """Exchangeable estimators: every p-value falls below 0.05 in about 5 % of the
    experiments, and every interval covers the true difference, 0, as often as it says;
    a shift of eight tenths of a standard deviation is found nearly always."""
    rng = np.random.default_rng(12)
    experiments, runs = 300, 40
    null = {"mean_p": [], "bootstrap_p": [], "sign_p": [], "wilcoxon_p": []}
    covered = {"mean": [], "bootstrap": [], "median": []}
    found = []
    for e in range(experiments):
        a, b = rng.exponential(size=(2, runs))
        result = statistics.paired_comparison(a, b, seed=e)
        for name in null:
            null[name].append(getattr(result, name) < 0.05)
        for name in covered:
            covered[name].append(
                getattr(result, f"{name}_low") <= 0 <= getattr(result, f"{name}_high")
            )
        shifted = statistics.paired_comparison(a, a + rng.normal(0.8, 1.0, runs), seed=e)
        found.append(max(shifted.mean_p, shifted.bootstrap_p, shifted.wilcoxon_p) < 0.05)
    margin = 3 * np.sqrt(0.05 * 0.95 / experiments)
    for name, rejected in null.items():
        assert np.mean(rejected) < 0.05 + margin, name
    for name, hits in covered.items():
        assert np.mean(hits) > 0.95 - margin, name
    assert np.mean(found) > 0.95


def test_p_below_is_welchs_test_and_with_one_error_students():
    """Against scipy: two samples' means with their standard errors give Welch's one-sided
    p-value; a reference known exactly gives the one-sample t test's."""
    rng = np.random.default_rng(14)
    a, b = rng.normal(0.0, 1.0, 40), rng.normal(0.4, 3.0, 12)
    se_a, se_b = a.std(ddof=1) / np.sqrt(a.size), b.std(ddof=1) / np.sqrt(b.size)
    p = statistics.p_below(a.mean(), se_a, a.size - 1, b.mean(), se_b, b.size - 1)
    welch = stats.ttest_ind(a, b, equal_var=False, alternative="less").pvalue
    assert p == pytest.approx(welch, rel=1e-10)
    alone = statistics.p_below(a.mean(), se_a, a.size - 1, 0.3, 0.0, 1)
    assert alone == pytest.approx(stats.ttest_1samp(a, 0.3, alternative="less").pvalue, rel=1e-10)
    # Broadcast over entries; without any error, only the sign of the difference counts.
    both = statistics.p_below([1.0, 2.0, 2.0], 0.0, 5, [2.0, 2.0, 1.0], 0.0, 5)
    np.testing.assert_array_equal(both, [0.0, 1.0, 1.0])


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: statistics.bootstrap_mean([1.0]), ValueError, "two runs"),
        (lambda: statistics.bootstrap_mean([1.0, np.nan]), ValueError, "finite"),
        (lambda: statistics.bootstrap_mean(["a", "b"]), TypeError, "real numbers"),
        (lambda: statistics.bootstrap_mean([1.0, 2.0], probability=1.5), ValueError, "probability"),
        (lambda: statistics.bootstrap_mean([1.0, 2.0], resamples=0), ValueError, "resamples"),
        (lambda: statistics.bootstrap_mean([1.0, 2.0], resamples=2.5), TypeError, "resamples"),
        (lambda: statistics.mean_interval([1.0, 2.0], probability=0), ValueError, "probability"),
        (lambda: statistics.paired_comparison([1.0, 2.0], [1.0, 2.0, 3.0]), ValueError, "a and b"),
        (lambda: statistics.paired_comparison([1.0, np.inf], [1.0, 2.0]), ValueError, "a must"),
        (
            lambda: statistics.paired_comparison(np.ones((3, 2)), np.ones((3, 2))),
            ValueError,
            "one value",
        ),
        (lambda: statistics.p_below(1.0, -0.1, 5, 1.0, 0.1, 5), ValueError, "error must"),
        (lambda: statistics.p_below(1.0, 0.1, 0, 1.0, 0.1, 5), ValueError, "degrees must"),
        (lambda: statistics.p_below(np.nan, 0.1, 5, 1.0, 0.1, 5), ValueError, "value must"),
        (lambda: statistics.p_below(1.0, 0.1, 5, "a", 0.1, 5), TypeError, "reference must"),
    ],
)
def test_bad_input_is_named(call, error, match):
    with pytest.raises(error, match=match):
        call()
