"""Bad input to the filters and what they are built from: a ValueError (or a TypeError, for
a value of the wrong kind) that names the argument, before any work is done.

tests/test_filters_agv.py covers the EKF's settings; this file covers the rest: the
measurements, the scenario and its sensors, the initial mean and covariance, for both
filters, a single Gaussian and a Gaussian sum, one run and a batch.
"""

import dataclasses

import numpy as np
import pytest

import agv
from agv import filters
from agv.measurements import Measurements
from agv.scenario import Sensor

FILTERS = [
    pytest.param(filters.ekf, 1, id="ekf"),
    pytest.param(filters.ukf, 1, id="ukf"),
    pytest.param(filters.ekf, 9, id="gs-ekf"),
    pytest.param(filters.ukf, 9, id="gs-ukf"),
]


@pytest.fixture(scope="module")
def scenario():
    return dataclasses.replace(agv.case_study(), duration=1.0)


@pytest.fixture(scope="module")
def batch(scenario):
    return agv.simulate_many(scenario, 2, 0, progress=False)


@pytest.mark.parametrize(("estimator", "components"), FILTERS)
@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"x0": np.full(6, np.inf)}, "x0"),
        ({"x0": np.full(6, np.nan)}, "x0"),
        ({"x0": np.zeros(7)}, "x0"),
        ({"x0": np.zeros((3, 6))}, "x0"),  # three means for a batch of two runs
        ({"P0": np.full((6, 6), np.nan)}, "P0"),
        ({"P0": np.full(6, 0.01)}, "P0"),  # the variances, not the matrix
        ({"P0": np.eye(6) + np.triu(np.full((6, 6), 0.1), 1)}, "P0"),  # not symmetric
        ({"P0": np.diag([1.0, 1.0, -1.0, 1.0, 1.0, 1.0])}, "P0"),
        ({"gate": 0.0}, "gate"),
        ({"gate": 1.0}, "gate"),
        ({"gate": np.nan}, "gate"),
        ({"components": 0}, "components"),
        ({"store": "events"}, "store"),
        ({"method": "rk45"}, "method"),
        ({"timing": "late"}, "timing"),
    ],
)
def test_bad_starts_and_settings_are_named(scenario, batch, estimator, components, change, name):
    arguments = {"x0": batch.x0_estimate, "components": components, **change}
    with pytest.raises(ValueError, match=name):
        estimator(batch.measurements, scenario, **arguments)


@pytest.mark.parametrize(("estimator", "components"), FILTERS)
def test_values_of_the_wrong_kind_are_named(scenario, batch, estimator, components):
    run = batch.run(0)
    with pytest.raises(TypeError, match="measurements"):
        estimator(run.measurements.values, scenario, run.x0_estimate, components=components)
    with pytest.raises(TypeError, match="scenario"):
        estimator(run.measurements, None, run.x0_estimate, components=components)
    with pytest.raises(TypeError, match="gate"):
        estimator(run.measurements, scenario, run.x0_estimate, gate="0.999")
    with pytest.raises(TypeError, match="components"):
        estimator(run.measurements, scenario, run.x0_estimate, components=2.5)


@pytest.mark.parametrize(
    ("change", "name"),
    [({"kappa": -8.0}, "lambda"), ({"beta": np.nan}, "beta"), ({"alpha": -1.0}, "alpha")],
)
def test_bad_unscented_parameters_are_named(scenario, batch, change, name):
    with pytest.raises(ValueError, match=name):
        filters.ukf(batch.measurements, scenario, batch.x0_estimate, components=1, **change)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf])
def test_measurements_the_scenario_does_not_describe_are_named(
    scenario, batch, estimator, simulated
):
    run = batch.run(0)
    early = Measurements([-0.1, 0.0], ["x", "x"], [0.0, 0.0])
    with pytest.raises(ValueError, match="sample times"):
        estimator(early, scenario, run.x0_estimate)
    whole = simulated.case_study(0).measurements  # 30 s for a 1 s scenario
    with pytest.raises(ValueError, match="sample times"):
        estimator(whole, scenario, run.x0_estimate)
    without_range = dataclasses.replace(
        scenario, sensors=tuple(s for s in scenario.sensors if s.name != "d_a")
    )
    with pytest.raises(ValueError, match="d_a"):
        estimator(run.measurements, without_range, run.x0_estimate)
    # A sensor no scenario of the AGV has: the stream may name it, the filters refuse it.
    gps = Measurements([0.0, 0.1], ["x", "gps"], [0.0, 1.0])
    with pytest.raises(ValueError, match="gps"):
        estimator(gps, scenario, run.x0_estimate)


@pytest.mark.parametrize(
    ("times", "sensors", "values", "name"),
    [
        ([0.0, np.nan], ["x", "x"], [0.0, 1.0], "times"),
        ([0.0, np.inf], ["x", "x"], [0.0, 1.0], "times"),
        ([0.1, 0.0], ["x", "x"], [0.0, 1.0], "times"),
        ([0.0, 0.1], ["x", ""], [0.0, 1.0], "sensors"),
        ([0.0, 0.1], ["x", "x"], [0.0, -np.inf], "values"),
        ([0.0, 0.1], ["x", "x"], np.zeros((2, 2, 2)), "values"),
        ([0.0, 0.1], ["x", "x"], np.zeros((2, 3)), "same length"),
    ],
)
def test_bad_measurements_are_named(times, sensors, values, name):
    with pytest.raises(ValueError, match=name):
        Measurements(times, sensors, values)


def test_batches_of_other_runs_are_refused(batch):
    other = agv.simulate(dataclasses.replace(batch.scenario, duration=2.0), 0).measurements
    with pytest.raises(ValueError, match=r"runs\[1\]"):
        Measurements.stack([batch.measurements.run(0), other])


@pytest.mark.parametrize(
    ("fields", "name"),
    [
        ({"variance": -1e-4}, "variance"),
        ({"variance": 0.0}, "variance"),
        ({"variance": np.nan}, "variance"),
        ({"period": -0.05}, "period"),
        ({"name": "gps"}, "name"),
    ],
)
def test_negative_variances_and_other_bad_sensors_are_named(fields, name):
    arguments = {"name": "x", "period": 0.05, "variance": 1e-4, **fields}
    with pytest.raises(ValueError, match=name):
        Sensor(**arguments)


@pytest.mark.parametrize(
    ("fields", "name"),
    [
        ({"input_noise_cov": np.diag([-3.6e-3, 1e-6])}, "input_noise_cov"),
        ({"input_noise_cov": np.full((2, 2), np.nan)}, "input_noise_cov"),
        ({"P0": np.diag([0.05, 0.05, -0.03, 0.03, 0.05, 0.05])}, "P0"),
        ({"x0": [0.0, 0.0, np.nan, 0.0, 0.0, 0.0]}, "x0"),
    ],
)
def test_negative_variances_in_the_scenario_are_named(fields, name):
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(agv.case_study(), **fields)
