"""The posterior Cramer-Rao bound: exact on a linear model, below the filters on the AGV."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from linear_reference import linear_case
from scipy.stats import chi2

from agv import filters, metrics
from agv.bound import posterior_crb
from agv.measurements import Measurements
from agv.scenario import Sensor, case_study
from agv.simulation import simulate_many


def test_on_a_linear_model_the_bound_is_the_kalman_filters_covariance():
    system, scenario, measurements, x0 = linear_case()
    steps = scenario.n_steps
    values = np.stack([measurements.values, measurements.values])
    values[1, [2, 7]] = np.nan  # a missing sample brings no information
    batch = Measurements(measurements.times, measurements.sensors, values)
    truths = SimpleNamespace(
        scenario=scenario,
        x=np.zeros((2, steps + 1, 6)),
        input_noise=np.zeros((2, steps, 2)),
        measurements=batch,
    )
    bound = posterior_crb(truths, system=system)
    kalman = filters.ekf(batch, scenario, np.stack([x0, x0]), system=system, **filters.PLAIN)
    np.testing.assert_allclose(bound.runs_cov, kalman.P, rtol=1e-9, atol=1e-12)
    # The average of the two runs' information, inverted.
    information = np.linalg.inv(kalman.P).mean(axis=0)
    np.testing.assert_allclose(bound.cov, np.linalg.inv(information), rtol=1e-9, atol=1e-12)


#: Prior truths of the case study: ENSEMBLES ensembles of RUNS runs, one batch.
ENSEMBLES, RUNS = 5, 30
#: False-alarm probability of one ensemble's test, over all its comparisons.
FALSE_ALARM = 1e-3


@pytest.fixture(scope="module")
def prior_truths():
    """The truths, each run's bound along its own truth, and every filter's errors."""
    scenario = case_study()
    truths = simulate_many(scenario, ENSEMBLES * RUNS, 3, start="prior", progress=False)
    bound = posterior_crb(truths)
    errors = {
        estimator.__name__: metrics.errors(
            estimator(truths.measurements, scenario, truths.x0_estimate, store="grid",
                      **filters.PLAIN).x,
            truths.x,
        )
        for estimator in (filters.ekf, filters.ukf)
    }  # fmt: skip
    return bound, errors


@pytest.mark.parametrize("ensemble", range(ENSEMBLES))
def test_the_bound_lies_below_every_filters_mean_squared_error_on_prior_truths(
    prior_truths, ensemble
):
    """Truths drawn from the prior: the Bayesian ensemble the bound is about (van Trees:
    no estimator's MSE is below it). If a filter's errors at a time are zero-mean Gaussian
    with variance sigma^2 >= B, the MSE of N runs is sigma^2 chi2(N) / N, below
    B chi2.ppf(a, N) / N with probability a at most. The test makes one comparison for
    each grid time, state and filter (601 x 6 x 2 = 7212), at a = FALSE_ALARM / 7212
    (Bonferroni): the whole test raises a false alarm with probability FALSE_ALARM at most.
    The other side has no theorem on this ensemble: the filters are not efficient here (the
    MSE after 15 s is, in the median, 3 to 360 times the bound), so a bound too small
    cannot be told from the filters' own loss; the linear model above pins it both ways.
    """
    bound, errors = prior_truths
    runs = slice(ensemble * RUNS, (ensemble + 1) * RUNS)
    # The ensemble's bound: its runs' information averaged (Bound.cov's definition).
    cov = replace(bound, runs_cov=bound.runs_cov[runs]).with_average("information").cov
    comparisons = len(errors) * cov.shape[0] * cov.shape[1]
    floor = np.diagonal(cov, axis1=-2, axis2=-1) * chi2.ppf(FALSE_ALARM / comparisons, RUNS) / RUNS
    for name, error in errors.items():
        mse = np.mean(error[runs] ** 2, axis=0)
        assert np.all(mse >= floor), (name, np.min(mse / floor))


def test_the_two_averages_of_the_runs_bounds_are_each_others():
    """Averaging the information (the bound of the ensemble) or the covariances (the mean
    of the runs' bounds) of the same recursion; the second is the larger (Jensen)."""
    truths = simulate_many(replace(case_study(), duration=2.0), 6, 4, start="prior",
                           progress=False)  # fmt: skip
    information = posterior_crb(truths)
    covariance = posterior_crb(truths, average="covariance")
    np.testing.assert_allclose(
        information.with_average("covariance").cov, covariance.cov, rtol=1e-12
    )
    np.testing.assert_allclose(
        covariance.with_average("information").cov, information.cov, rtol=1e-12
    )
    gap = np.linalg.eigvalsh(covariance.cov - information.cov)
    assert np.all(gap >= -1e-12 * np.abs(covariance.cov).max()) and gap.max() > 0


def test_other_sensors_give_the_kalman_filter_of_those_sensors_on_the_same_samples():
    """``sensors=`` keeps the truths and their sample times and changes the variances."""

    system, scenario, measurements, x0 = linear_case()
    steps = scenario.n_steps
    truths = SimpleNamespace(
        scenario=scenario,
        x=np.zeros((1, steps + 1, 6)),
        input_noise=np.zeros((1, steps, 2)),
        measurements=measurements,
    )
    better = tuple(
        replace(sensor, variance=sensor.variance / 4) if sensor.name == "x" else sensor
        for sensor in scenario.sensors
    )
    bound = posterior_crb(truths, sensors=better, system=system)
    other = replace(scenario, sensors=better)
    kalman = filters.ekf(measurements, other, x0, system=system, **filters.PLAIN)
    np.testing.assert_allclose(bound.runs_cov[0], kalman.P, rtol=1e-9, atol=1e-12)
    # A better sensor can only lower the bound.
    same = posterior_crb(truths, system=system)
    gap = np.linalg.eigvalsh(same.cov - bound.cov)
    assert np.all(gap >= -1e-12) and gap.max() > 0
    slower = tuple(Sensor(s.name, 2 * s.period, s.variance) for s in scenario.sensors)
    with pytest.raises(ValueError, match="periods"):
        posterior_crb(truths, sensors=slower, system=system)
    with pytest.raises(ValueError, match="periods"):
        posterior_crb(truths, sensors=scenario.sensors[:3], system=system)
