"""A model that is not the AGV through the same filters, smoothers and bound.

Three states, one input, sensors named after beacons, an irregular grid and samples at
irregular times: only what ``agv.filters.system.FilterScenario`` and ``System`` ask for.
On a linear model the EKF and the UKF are both the exact Kalman filter, so they must
agree; the bound along any truth is that filter's covariance.
"""

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from agv import filters, metrics
from agv.bound import linearised_at_truth
from agv.filters import FilterScenario, LinearSystem
from agv.measurements import Measurements
from agv.scenario import InputProfile


@dataclass(frozen=True)
class Beacon:
    name: str
    variance: float


@dataclass(frozen=True)
class BeaconScenario:
    """What the filters read of a scenario, and nothing of the AGV's."""

    name: str
    grid: np.ndarray
    inputs: InputProfile
    input_noise_cov: np.ndarray
    sensors: tuple[Beacon, ...]
    P0: np.ndarray


@pytest.fixture(scope="module")
def case():
    rng = np.random.default_rng(4)
    grid = np.cumsum(np.r_[0.0, rng.uniform(0.03, 0.09, size=30)])  # odometry times
    scenario = BeaconScenario(
        name="beacons",
        grid=grid,
        inputs=InputProfile(grid, rng.normal(size=(grid.size, 1))),
        input_noise_cov=np.array([[0.2]]),
        sensors=(Beacon("beacon_north", 0.02), Beacon("beacon_12", 0.05)),
        P0=np.diag([0.5, 0.3, 0.2]),
    )
    system = LinearSystem(
        A=0.5 * rng.normal(size=(3, 3)) - np.eye(3),
        B=rng.normal(size=(3, 1)),
        C={"beacon_north": rng.normal(size=3), "beacon_12": rng.normal(size=3)},
    )
    samples = {
        beacon.name: (np.sort(rng.uniform(0, grid[-1], size=25)), rng.normal(size=25))
        for beacon in scenario.sensors
    }
    return scenario, system, Measurements.from_samples(samples), rng.normal(size=3)


def test_the_scenario_is_one_the_filters_read(case):
    assert isinstance(case[0], FilterScenario)


@pytest.mark.parametrize("components", [1, 3])
def test_ekf_and_ukf_are_the_same_kalman_filter_of_a_second_model(case, components):
    scenario, system, measurements, x0 = case
    options = {"system": system, "gate": None, "components": components}
    extended = filters.ekf(measurements, scenario, x0, **options)
    unscented = filters.ukf(measurements, scenario, x0, **options)
    assert extended.x.shape == (scenario.grid.size, 3) and extended.angle_states == ()
    np.testing.assert_array_equal(extended.t, scenario.grid)
    np.testing.assert_allclose(unscented.x, extended.x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(unscented.P, extended.P, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(
        unscented.events.log_likelihood, extended.events.log_likelihood, rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(
        filters.urts(unscented).x, filters.rts(extended).x, rtol=1e-9, atol=1e-9
    )
    # Every sample is in one event, and the records say which, with its whole name.
    events = extended.events
    assert events.dof.sum() == len(measurements)
    present = events.records >= 0
    np.testing.assert_array_equal(
        events.sensors[present], measurements.sensors[events.records[present]]
    )
    error, nees = metrics.estimation_errors(extended, np.zeros_like(extended.x))
    assert error.shape == extended.x.shape and nees.shape == scenario.grid.shape


def test_the_bound_of_a_second_model_is_its_kalman_filters_covariance(case):
    scenario, system, measurements, x0 = case
    truths = SimpleNamespace(
        scenario=scenario,
        x=np.zeros((1, scenario.grid.size, 3)),
        input_noise=np.zeros((1, scenario.grid.size - 1, 1)),
        measurements=measurements,
    )
    bound = linearised_at_truth(truths, system=system)
    kalman = filters.ekf(measurements, scenario, x0, system=system, **filters.PLAIN)
    np.testing.assert_allclose(bound.runs_cov[0], kalman.P, rtol=1e-9, atol=1e-12)


def test_a_sensor_the_scenario_lacks_and_a_missing_model_are_named(case):
    scenario, system, measurements, x0 = case
    other = Measurements([0.0], ["beacon_7"], [1.0])
    with pytest.raises(ValueError, match="beacon_7"):
        filters.ekf(other, scenario, x0, system=system)
    with pytest.raises(TypeError, match="system"):
        filters.ekf(measurements, scenario, x0)
