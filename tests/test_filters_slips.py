"""The report's EKF-listing slips as the filters reproduce them (checks 2 and 3 of the
book's "Checks on the report", measured in chapter 05-ekf)."""

import numpy as np
import pytest

from agv.filters import AgvSystem
from agv.params import VehicleParams


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(1)
    return rng.normal(size=(5, 6)) + np.array([1.0, 2.0, 0.3, 1.2, 0.4, 12.0])


def test_the_psi_dot_slip_reads_the_encoder_as_the_steering_rate(states):
    plain = AgvSystem(VehicleParams())
    slipped = AgvSystem(VehicleParams(), slips=frozenset({"psi_dot"}))
    outputs, rows = slipped.measure_and_jacobian(states, ("psi",))
    np.testing.assert_allclose(outputs[:, 0], states[:, 4])
    np.testing.assert_array_equal(rows[:, 0], np.broadcast_to(np.eye(6)[4], (5, 6)))
    np.testing.assert_allclose(plain.measure(states, ("psi",))[:, 0], states[:, 3])
    # The other sensors are untouched.
    others = ("phi_dot", "x", "d_a")
    np.testing.assert_array_equal(slipped.measure(states, others), plain.measure(states, others))


def test_the_ipy_slip_acts_on_the_steering_rate_first(states):
    u = np.array([10.0, 0.05])
    plain = AgvSystem(VehicleParams()).flow(states, u, 0.05)
    slipped = AgvSystem(VehicleParams(), slips=frozenset({"ipy"})).flow(states, u, 0.05)
    difference = np.abs(slipped - plain)
    assert np.all(difference[:, 4] > 1e-6)
    # Within one step the rate error reaches the angle only through the later RK4 stages:
    # about half a step's worth of it.
    assert np.all(difference[:, 3] < 0.05 * difference[:, 4] + 1e-12)
