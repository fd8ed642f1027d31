"""The Van Trees bound: the Kalman covariance on a linear model, below the minimum mean
squared error on the scalar counter-example where the linearised-at-the-truth
construction lies above it."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from linear_reference import linear_case
from scalar_reference import (
    SIGMA_V,
    RampSystem,
    bayes_risk_first_step,
    expected_sigmoid_squared,
    linearised_at_truth_first_step,
    ramp_scenario,
    ramp_truths,
)

from agv import filters, metrics, statistics
from agv.bound import linearised_at_truth
from agv.measurements import Measurements
from agv.scenario import case_study
from agv.simulation import simulate_many
from agv.van_trees import van_trees_bound


def _truths(scenario, x, noise, measurements):
    return SimpleNamespace(scenario=scenario, x=x, input_noise=noise, measurements=measurements)


def test_on_a_linear_model_the_bound_is_the_kalman_filters_covariance():
    """With one truth the expectations are exact; the bound is the posterior covariance,
    the Kalman filter's, whatever the truth (here the states' values do not matter)."""
    system, scenario, measurements, x0 = linear_case()
    steps = scenario.n_steps
    truths = _truths(scenario, np.zeros((1, steps + 1, 6)), np.zeros((1, steps, 2)), measurements)
    bound = van_trees_bound(truths, system=system, groups=1)
    kalman = filters.ekf(measurements, scenario, x0, system=system, **filters.PLAIN)
    np.testing.assert_allclose(bound.cov, kalman.P, rtol=1e-9, atol=1e-12)


def test_missing_samples_bring_no_information_in_their_own_run():
    """Two linear truths with the same samples but two missing in the second: the
    bound from both is C J^-1 C^T with J the mean of the two Kalman informations of the
    whole parameter, which for a linear model is the information of the mean."""
    system, scenario, measurements, x0 = linear_case()
    steps = scenario.n_steps
    values = np.stack([measurements.values, measurements.values])
    values[1, [2, 7]] = np.nan
    batch = Measurements(measurements.times, measurements.sensors, values)
    truths = _truths(scenario, np.zeros((2, steps + 1, 6)), np.zeros((2, steps, 2)), batch)
    both = van_trees_bound(truths, system=system, groups=2, error_every=1)
    kalman = filters.ekf(batch, scenario, np.stack([x0, x0]), system=system, **filters.PLAIN)
    # Each group is one truth: its bound is that run's Kalman covariance.
    np.testing.assert_allclose(both.group_cov, kalman.P, rtol=1e-9, atol=1e-12)
    # A missing sample can only raise the bound, and the mean information lies between.
    gap = np.linalg.eigvalsh(both.group_cov[1] - both.cov)
    assert np.all(gap >= -1e-12) and gap.max() > 1e-6


def test_the_counter_example_the_bound_is_below_the_mmse_and_the_old_construction_above():
    """x1 = x0 + w, z0 = softplus(20 x0) / 20 + v, sigma_v = 0.05, unit variances:
    estimate x1 from z0. Quadrature gives the minimum mean squared error (1.209), the
    Van Trees bound (1.005) and the covariance of an EKF linearised at each truth,
    averaged as information (1.292). The code's Monte Carlo estimates over truths from
    the prior must match the bound's and the construction's quadrature values within
    their Monte Carlo errors, and they lie on either side of the MMSE."""
    scenario, P0 = ramp_scenario(steps=1)
    runs = 20000
    x, noise, measurements = ramp_truths(scenario, 1.0, runs, seed=5, observed=[True, False])
    truths = _truths(scenario, x, noise, measurements)
    system = RampSystem()
    bound = van_trees_bound(truths, P0=P0, system=system, groups=10, error_every=1)
    estimate = bound.cov[1, 0, 0]
    exact = 1.0 + 1.0 / (1.0 + expected_sigmoid_squared(1.0) / SIGMA_V**2)
    assert abs(estimate - exact) < 4 * bound.standard_error[1, 0, 0] + abs(bound.bias[1, 0, 0])
    mmse = bayes_risk_first_step()
    assert exact == pytest.approx(1.005, abs=1e-3)
    assert mmse == pytest.approx(1.209, abs=1e-3)
    assert estimate < mmse - 0.1
    # The old construction: an EKF's Riccati recursion along each truth, averaged as
    # information over the runs. Its Monte Carlo error by the delta method.
    old = linearised_at_truth(truths, P0=P0, system=system)
    information = 1.0 / old.runs_cov[:, 1, 0, 0]
    error = information.std() / np.sqrt(runs) / information.mean() ** 2
    assert old.cov[1, 0, 0] == pytest.approx(linearised_at_truth_first_step(), abs=4 * error)
    assert old.cov[1, 0, 0] > mmse + 0.05


def test_the_monte_carlo_error_and_the_groups_are_checked():
    scenario, P0 = ramp_scenario(steps=1)
    x, noise, measurements = ramp_truths(scenario, 1.0, 3, seed=1)
    truths = _truths(scenario, x, noise, measurements)
    with pytest.raises(ValueError, match="groups"):
        van_trees_bound(truths, P0=P0, system=RampSystem(), groups=4)
    with pytest.raises(TypeError, match="groups"):
        van_trees_bound(truths, P0=P0, system=RampSystem(), groups=2.0)
    with pytest.raises(ValueError, match="until"):
        van_trees_bound(truths, P0=P0, system=RampSystem(), groups=1, until=-0.1)
    with pytest.raises(TypeError, match="until"):
        van_trees_bound(truths, P0=P0, system=RampSystem(), groups=1, until="1 s")
    one = van_trees_bound(truths, P0=P0, system=RampSystem(), groups=1)
    with pytest.raises(ValueError, match="2 groups"):
        one.standard_error  # noqa: B018


def test_other_sensors_give_the_kalman_covariance_of_those_sensors():
    system, scenario, measurements, x0 = linear_case()
    steps = scenario.n_steps
    truths = _truths(scenario, np.zeros((1, steps + 1, 6)), np.zeros((1, steps, 2)), measurements)
    better = tuple(
        replace(sensor, variance=sensor.variance / 4) if sensor.name == "x" else sensor
        for sensor in scenario.sensors
    )
    bound = van_trees_bound(truths, sensors=better, system=system, groups=1)
    kalman = filters.ekf(measurements, replace(scenario, sensors=better), x0, system=system,
                         **filters.PLAIN)  # fmt: skip
    np.testing.assert_allclose(bound.cov, kalman.P, rtol=1e-9, atol=1e-12)
    # Up to a time: the same bound on the grid times until then, and no more of them.
    early = van_trees_bound(truths, sensors=better, system=system, groups=1, until=0.52)
    assert early.t[-1] == pytest.approx(0.5) and early.t.size == 11
    np.testing.assert_array_equal(early.cov, bound.cov[:11])


#: Truths of the case study, cut to its first DURATION s: RUNS for the filters, and
#: BOUND_RUNS others for the bound.
DURATION, RUNS, BOUND_RUNS = 5.0, 150, 200
#: False-alarm probability of the whole test.
FALSE_ALARM = 1e-3


def test_on_the_agv_the_bound_lies_below_every_filters_mean_squared_error():
    """Van Trees' inequality on truths drawn from the prior: no estimator's MSE is below
    the bound. Both sides are estimates, from independent truths: the MSE of RUNS runs,
    with the standard error of a mean over them (RUNS - 1 degrees of freedom), and the
    bound less its estimated upward bias, with the standard error of its groups (groups -
    1). Welch's test of the two combined (statistics.p_below), one-sided, at each grid
    time, state and filter, each at FALSE_ALARM / comparisons (Bonferroni)."""
    scenario = replace(case_study(), duration=DURATION)
    truths = simulate_many(scenario, RUNS, 3, start="prior", progress=False)
    others = simulate_many(scenario, BOUND_RUNS, 4, start="prior", progress=False)
    bound = van_trees_bound(others, groups=10, error_every=1)
    variance = np.diagonal(bound.cov - bound.bias, axis1=1, axis2=2)
    variance_error = np.diagonal(bound.standard_error, axis1=1, axis2=2)
    groups = bound.group_cov.shape[0]
    comparisons = 2 * variance.size
    for estimator in (filters.ekf, filters.ukf):
        result = estimator(truths.measurements, scenario, truths.x0_estimate, store="grid",
                           **filters.PLAIN)  # fmt: skip
        squared = metrics.errors(result.x, truths.x) ** 2
        mse, mse_error = squared.mean(axis=0), squared.std(axis=0, ddof=1) / np.sqrt(RUNS)
        p = statistics.p_below(mse, mse_error, RUNS - 1, variance, variance_error, groups - 1)
        assert np.all(p >= FALSE_ALARM / comparisons), (estimator.__name__, p.min())
    # The bound is not the prior: the samples bring information on every state.
    assert np.all(bound.std[-1] < np.sqrt(np.diag(scenario.P0)))
