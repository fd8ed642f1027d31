"""Observability from the Lie derivatives of the sensors along the dynamics."""

import numpy as np
import pytest
import sympy as sp

from agv import model, observability
from agv import symbolic as sym

ALL = model.SENSOR_NAMES
MOVING = np.array([[1.0, -0.5, 0.4, 0.3, 0.2, 2.0]])
TORQUE = np.array([10.0, 0.05])


def test_the_first_lie_derivative_is_the_outputs_rate_of_change():
    lie = observability.lie_derivatives(1, ("x", "d_a"))
    values = sp.lambdify(
        [*sym.STATE, *sym.INPUT], list(lie[2:, 0].subs(model.parameter_substitution()))
    )
    rate = values(*MOVING[0], *TORQUE)
    f = model.continuous_dynamics(MOVING[0], TORQUE)
    x, y = MOVING[0, :2]
    rho = np.sqrt(x**2 + y**2 + model.RANGE_SOFTENING**2)
    np.testing.assert_allclose(rate, [f[0], (x * f[0] + y * f[1]) / rho], rtol=1e-12)


def test_the_numeric_matrix_is_the_jacobian_of_the_lie_derivatives():
    lie = observability.lie_derivatives(2, ALL).subs(model.parameter_substitution())
    values = sp.lambdify([*sym.STATE, *sym.INPUT], list(lie))
    matrix = observability.numeric_matrix(MOVING, TORQUE, 2, ALL)[0]
    step = 1e-6
    for i in range(6):
        delta = np.zeros(6)
        delta[i] = step
        column = (
            np.array(values(*(MOVING[0] + delta), *TORQUE))
            - np.array(values(*(MOVING[0] - delta), *TORQUE))
        ) / (2 * step)
        np.testing.assert_allclose(matrix[:, i], column, rtol=1e-6, atol=1e-6)


def test_at_rest_at_the_origin_two_states_are_unobservable():
    rest = {state: 0 for state in sym.STATE}
    rank, _ = observability.symbolic_rank(rest, 1)
    assert rank == 4


def test_moving_off_the_origin_every_state_is_observable_and_the_lidar_is_indispensable():
    assert np.linalg.matrix_rank(observability.numeric_matrix(MOVING, TORQUE, 2, ALL)[0]) == 6
    for dropped in ("x", "d_a"):
        kept = tuple(name for name in ALL if name != dropped)
        assert np.linalg.matrix_rank(observability.numeric_matrix(MOVING, TORQUE, 2, kept)[0]) == 5
    for dropped in ("phi_dot", "psi"):
        kept = tuple(name for name in ALL if name != dropped)
        assert np.linalg.matrix_rank(observability.numeric_matrix(MOVING, TORQUE, 2, kept)[0]) == 6


def test_scaling_puts_the_singular_values_in_noise_units():
    """Doubling every noise standard deviation halves every scaled singular value."""
    options = {"order": 1, "sensors": ALL, "state_std": np.ones(6), "time_scale": 1.0}
    base = observability.local_observability(MOVING, TORQUE, noise_std=[1, 1, 1, 1], **options)
    noisy = observability.local_observability(MOVING, TORQUE, noise_std=[2, 2, 2, 2], **options)
    np.testing.assert_allclose(noisy.singular_values, base.singular_values / 2, rtol=1e-12)
    assert base.rank[0] == 6 and np.isfinite(base.condition[0])


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="sensors"):
        observability.lie_derivatives(1, ("gps",))
    with pytest.raises(ValueError, match="order"):
        observability.lie_derivatives(-1)
    with pytest.raises(ValueError, match="noise_std"):
        observability.local_observability(
            MOVING, TORQUE, order=1, sensors=ALL, noise_std=[1, 1], state_std=np.ones(6),
            time_scale=1.0,
        )  # fmt: skip


def test_a_selection_of_sensors_is_its_rows_of_the_matrix_for_all():
    kept = ("d_a", "phi_dot")  # not in the order of ALL
    full = observability.numeric_matrix(MOVING, TORQUE, 1, ALL)[0]
    rows = [ALL.index(name) + k * len(ALL) for k in range(2) for name in kept]
    np.testing.assert_array_equal(
        observability.numeric_matrix(MOVING, TORQUE, 1, kept)[0], full[rows]
    )
    assert observability.lie_derivatives(1, kept)[0] == sym.measurement_model()["d_a"]
