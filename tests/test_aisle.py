"""The straight aisle: the forklift's own model, its simulation, and its exact posterior.

The linear model must be the nonlinear model itself on straight driving (not only its
tangent); the simulation must follow the constant-acceleration motion the model gives;
and the package's filters and smoothers must equal the batch conditioning of the whole
path, computed with no recursion.
"""

import numpy as np
import pytest

import agv
from agv import aisle, model
from agv.measurements import Measurements


@pytest.fixture(scope="module")
def case():
    system = aisle.straight_aisle()
    scenario = aisle.aisle_scenario(duration=2.0)
    return system, scenario, aisle.simulate_linear(system, scenario, seed=3)


def straight_states(rng, count):
    """States on the aisle's axis with the steering straight: theta = psi = psi_dot = 0."""
    states = np.zeros((count, 6))
    states[:, 0] = rng.normal(size=count)
    states[:, 5] = rng.normal(scale=3.0, size=count)
    return states


def test_on_straight_driving_the_forklift_is_exactly_the_linear_system():
    rng = np.random.default_rng(0)
    system = aisle.straight_aisle()
    x = straight_states(rng, 5)
    u = np.column_stack([rng.normal(scale=10.0, size=5), np.zeros(5)])
    np.testing.assert_allclose(
        model.continuous_dynamics(x, u), x @ system.A.T + u @ system.B.T, atol=1e-12
    )
    # The drive does not feel the steering there: the mass matrix is diagonal at psi = 0.
    assert model.mass_matrix(x[0])[0, 1] == pytest.approx(0.0, abs=1e-12)


def test_the_aisle_sensors_are_the_forklifts():
    rng = np.random.default_rng(1)
    system = aisle.straight_aisle()
    x = rng.normal(size=(4, 6))
    np.testing.assert_allclose(
        system.measure(x, aisle.AISLE_SENSORS), model.measure(x, aisle.AISLE_SENSORS)
    )


def test_the_range_on_the_aisle_is_the_lidars_and_its_slope_the_derivative():
    x = np.array([[-0.3], [0.02], [1.5]])
    rho = aisle.aisle_range(x)
    np.testing.assert_allclose(rho[:, 0], np.sqrt(x[:, 0] ** 2 + model.RANGE_SOFTENING**2))
    step = 1e-7
    slope = (aisle.aisle_range(x + step) - aisle.aisle_range(x - step)) / (2 * step)
    np.testing.assert_allclose(aisle.aisle_range_jacobian(x)[:, :, 0], slope, rtol=1e-6)
    with pytest.raises(ValueError, match="x"):
        aisle.aisle_range(np.zeros(3))


def test_without_noise_the_run_accelerates_uniformly_from_rest():
    """x(t) = r_P (tau / M_11) t^2 / 2 from rest under a constant torque."""
    system = aisle.straight_aisle()
    scenario = aisle.aisle_scenario(duration=1.0)
    quiet = agv.Scenario(
        "quiet", "no input noise", scenario.duration, scenario.inputs, np.zeros((2, 2)),
        scenario.sensors, scenario.x0, scenario.P0,
    )  # fmt: skip
    run = aisle.simulate_linear(system, quiet, seed=0)
    inertia = model.mass_matrix(np.zeros(6))[0, 0]
    acceleration = 10.0 / inertia
    np.testing.assert_allclose(run.x[:, 5], acceleration * run.t, atol=1e-12)
    np.testing.assert_allclose(
        run.x[:, 0], agv.VehicleParams().rp * acceleration * run.t**2 / 2, atol=1e-12
    )


def test_the_same_seed_gives_the_same_run_and_another_seed_another(case):
    system, scenario, run = case
    again = aisle.simulate_linear(system, scenario, seed=3)
    other = aisle.simulate_linear(system, scenario, seed=4)
    np.testing.assert_array_equal(run.x, again.x)
    np.testing.assert_array_equal(run.measurements.values, again.measurements.values)
    assert not np.allclose(run.measurements.values, other.measurements.values)


@pytest.mark.parametrize("estimator", [agv.ekf, agv.ukf], ids=["ekf", "ukf"])
def test_the_filters_are_the_batch_conditioning_on_the_past(case, estimator):
    system, scenario, run = case
    result = estimator(run.measurements, scenario, run.x0_estimate, system=system, gate=None,
                       components=1)  # fmt: skip
    mean, cov = aisle.batch_posterior(
        system, scenario, run.measurements, run.x0_estimate, causal=True
    )
    np.testing.assert_allclose(result.x, mean, atol=1e-10)
    np.testing.assert_allclose(result.P, cov, atol=1e-12)


@pytest.mark.parametrize(
    ("estimator", "smoother"), [(agv.ekf, agv.rts), (agv.ukf, agv.urts)], ids=["rts", "urts"]
)
def test_the_smoothers_are_the_batch_conditioning_on_everything(case, estimator, smoother):
    system, scenario, run = case
    filtered = estimator(run.measurements, scenario, run.x0_estimate, system=system,
                         gate=None, components=1)  # fmt: skip
    mean, cov = aisle.batch_posterior(
        system, scenario, run.measurements, run.x0_estimate, causal=False
    )
    result = smoother(filtered)
    np.testing.assert_allclose(result.x, mean, atol=1e-10)
    np.testing.assert_allclose(result.P, cov, atol=1e-12)
    # Not trivially: the smoother moves the start, the filter's belief there.
    assert np.max(np.abs(result.x[0] - filtered.x[0])) > 1e-3


def test_a_missing_sample_is_left_out_of_the_batch(case):
    system, scenario, run = case
    values = run.measurements.values.copy()
    first_x = int(np.flatnonzero(run.measurements.sensors == "x")[0])  # the lidar at t = 0
    values[[first_x, 5]] = np.nan
    gappy = Measurements(run.measurements.times, run.measurements.sensors, values)
    full = aisle.batch_posterior(system, scenario, run.measurements, run.x0_estimate, causal=True)
    mean, cov = aisle.batch_posterior(system, scenario, gappy, run.x0_estimate, causal=True)
    filtered = agv.ekf(gappy, scenario, run.x0_estimate, system=system, gate=None, components=1)
    np.testing.assert_allclose(filtered.x, mean, atol=1e-10)
    assert cov[0, 0, 0] > full[1][0, 0, 0]


def test_samples_and_edges_off_the_grid_are_refused(case):
    system, scenario, run = case
    late = Measurements(run.measurements.times + 0.01, run.measurements.sensors,
                        run.measurements.values)  # fmt: skip
    with pytest.raises(ValueError, match="sample times"):
        aisle.batch_posterior(system, scenario, late, run.x0_estimate, causal=True)
    pulse = agv.Scenario(
        "pulse", "an edge inside a step", scenario.duration,
        agv.scenario.InputProfile.pulses(10.0, ((0.52, 0.9, 0.05),)),
        scenario.input_noise_cov, scenario.sensors, scenario.x0, scenario.P0,
    )  # fmt: skip
    with pytest.raises(ValueError, match="edges"):
        aisle.simulate_linear(system, pulse, seed=0)
