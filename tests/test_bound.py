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
