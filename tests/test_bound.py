"""The posterior Cramer-Rao bound: exact on a linear model, below the filters on the AGV."""

from types import SimpleNamespace

import numpy as np
from linear_reference import linear_case

from agv import filters
from agv.bound import posterior_crb
from agv.measurements import Measurements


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


def test_the_bound_lies_below_every_filters_mean_squared_error_on_prior_truths():
    """Truths drawn from the prior: the Bayesian ensemble the bound is about. Over 60 runs
    the filters' MSE stays above the bound at every grid time, within the Monte Carlo
    spread (the MSE of N runs is below its mean by a factor chi2.ppf(0.001, N) / N at
    most, one time in a thousand)."""
    from scipy.stats import chi2

    from agv import metrics
    from agv.scenario import case_study
    from agv.simulation import simulate_many

    scenario = case_study()
    truths = simulate_many(scenario, 60, 3, start="prior", progress=False)
    bound = posterior_crb(truths)
    floor = np.diagonal(bound.cov, axis1=-2, axis2=-1) * chi2.ppf(0.001, 60) / 60
    plain = {"components": 1, "gate": None}
    for estimator in (filters.ekf, filters.ukf):
        result = estimator(truths.measurements, scenario, truths.x0_estimate, store="grid", **plain)
        mse = metrics.rmse(metrics.errors(result.x, truths.x), axis=0) ** 2
        assert np.all(mse >= floor), estimator.__name__
    covariance = posterior_crb(truths, average="covariance")
    np.testing.assert_allclose(bound.with_average("covariance").cov, covariance.cov, rtol=1e-12)
    np.testing.assert_allclose(covariance.with_average("information").cov, bound.cov, rtol=1e-12)
    assert np.all(
        np.diagonal(covariance.cov, axis1=-2, axis2=-1)
        >= np.diagonal(bound.cov, axis1=-2, axis2=-1) * (1 - 1e-9)
    )


def test_other_sensors_give_the_kalman_filter_of_those_sensors_on_the_same_samples():
    """``sensors=`` keeps the truths and their sample times and changes the variances."""
    import dataclasses

    import pytest

    from agv.scenario import Sensor

    system, scenario, measurements, x0 = linear_case()
    steps = scenario.n_steps
    truths = SimpleNamespace(
        scenario=scenario,
        x=np.zeros((1, steps + 1, 6)),
        input_noise=np.zeros((1, steps, 2)),
        measurements=measurements,
    )
    better = tuple(
        dataclasses.replace(sensor, variance=sensor.variance / 4) if sensor.name == "x" else sensor
        for sensor in scenario.sensors
    )
    bound = posterior_crb(truths, sensors=better, system=system)
    other = dataclasses.replace(scenario, sensors=better)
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
