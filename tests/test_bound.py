"""The covariance of an EKF linearised at the truth: the Kalman filter's on a linear model,
its two averages, other sensors. It is not a bound (``tests/test_van_trees.py`` shows it
above the minimum mean squared error); the bound is the Van Trees bound."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from linear_reference import linear_case

from agv import filters
from agv.bound import linearised_at_truth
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
    bound = linearised_at_truth(truths, system=system)
    kalman = filters.ekf(batch, scenario, np.stack([x0, x0]), system=system, **filters.PLAIN)
    np.testing.assert_allclose(bound.runs_cov, kalman.P, rtol=1e-9, atol=1e-12)
    # The average of the two runs' information, inverted.
    information = np.linalg.inv(kalman.P).mean(axis=0)
    np.testing.assert_allclose(bound.cov, np.linalg.inv(information), rtol=1e-9, atol=1e-12)


def test_the_two_averages_of_the_runs_covariances_are_each_others():
    """Averaging the information or the covariances of the same recursion over the runs;
    the second is the larger (the matrix inverse is operator convex)."""
    truths = simulate_many(replace(case_study(), duration=2.0), 6, 4, start="prior",
                           progress=False)  # fmt: skip
    information = linearised_at_truth(truths)
    covariance = linearised_at_truth(truths, average="covariance")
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
    bound = linearised_at_truth(truths, sensors=better, system=system)
    other = replace(scenario, sensors=better)
    kalman = filters.ekf(measurements, other, x0, system=system, **filters.PLAIN)
    np.testing.assert_allclose(bound.runs_cov[0], kalman.P, rtol=1e-9, atol=1e-12)
    # A better sensor can only lower the covariance.
    same = linearised_at_truth(truths, system=system)
    gap = np.linalg.eigvalsh(same.cov - bound.cov)
    assert np.all(gap >= -1e-12) and gap.max() > 0
    slower = tuple(Sensor(s.name, 2 * s.period, s.variance) for s in scenario.sensors)
    with pytest.raises(ValueError, match="periods"):
        linearised_at_truth(truths, sensors=slower, system=system)
    with pytest.raises(ValueError, match="periods"):
        linearised_at_truth(truths, sensors=scenario.sensors[:3], system=system)
