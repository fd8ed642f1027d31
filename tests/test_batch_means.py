"""Batch means: the interval covers the mean of an autocorrelated series as often as it says."""

import numpy as np
import pytest

from agv.batch_means import mean_interval


def autoregressive(rng, n, coefficient=0.95):
    noise = rng.normal(size=n)
    series = np.empty(n)
    series[0] = noise[0] / np.sqrt(1 - coefficient**2)
    for k in range(1, n):
        series[k] = coefficient * series[k - 1] + noise[k]
    return series


def test_the_interval_covers_the_true_mean_of_an_autocorrelated_series():
    rng = np.random.default_rng(0)
    covered, naive = 0, 0
    trials = 300
    for _ in range(trials):
        series = 1.0 + autoregressive(rng, 4000)
        _, low, high = mean_interval(series, blocks=20)
        covered += low <= 1.0 <= high
        half = 1.96 * series.std() / np.sqrt(series.size)  # as if independent
        naive += abs(series.mean() - 1.0) <= half
    assert 0.90 <= covered / trials <= 0.99
    assert naive / trials < 0.6  # the independent interval would be far too narrow


def test_the_mean_is_the_series_mean_and_bad_arguments_are_named():
    values = np.arange(100.0)
    mean, low, high = mean_interval(values, blocks=10)
    assert mean == pytest.approx(values.mean()) and low < mean < high
    with pytest.raises(ValueError, match="blocks"):
        mean_interval(values, blocks=1)
    with pytest.raises(ValueError, match="probability"):
        mean_interval(values, probability=1.0)
    with pytest.raises(ValueError, match="1-D"):
        mean_interval(values.reshape(10, 10))
