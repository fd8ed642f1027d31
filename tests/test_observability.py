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


@pytest.mark.parametrize("left_out", ["x", "d_a"])
def test_the_null_direction_without_x_or_the_range_is_the_unseen_motion(left_out):
    """Rank 5 at random states and torques, the null vector along the symmetry's generator."""
    rng = np.random.default_rng(3)
    states = rng.normal(size=(20, 6)) * [2.0, 2.0, 1.0, 0.4, 0.5, 3.0]
    torques = rng.normal(size=(20, 2)) * [10.0, 0.1]
    kept = tuple(name for name in ALL if name != left_out)
    matrices = observability.numeric_matrix(states, torques, 2, kept)
    _, values, vectors = np.linalg.svd(matrices)
    assert np.all(values[:, 4] > 1e-6 * values[:, 0])  # rank 5, not less
    assert np.all(values[:, 5] < 1e-12 * values[:, 0])
    direction = observability.unseen_direction(states, left_out)
    alignment = np.abs(np.sum(vectors[:, -1] * direction, axis=1))
    np.testing.assert_allclose(alignment, 1.0, atol=1e-12)
    if left_out == "x":  # the rotation's generator, (-y, x, 1) before normalising
        np.testing.assert_allclose(direction[:, :3] / direction[:, 2:3],
                                   np.c_[-states[:, 1], states[:, 0], np.ones(20)])  # fmt: skip


@pytest.mark.parametrize(("left_out", "amount"), [("x", 0.3), ("d_a", 0.2)])
def test_the_other_sensors_outputs_are_unchanged_under_the_unseen_motion(left_out, amount):
    steps = 200
    torques = np.tile(TORQUE, (steps, 1))
    torques[50:80, 1] = 2.0  # steer, so the vehicle turns
    check = observability.check_symmetry(MOVING[0], torques, 0.05, left_out, amount)
    assert check.state_gap < 1e-11  # the moved trajectory is the trajectory of the moved start
    assert check.output_gap < 1e-11
    assert check.left_out_change > 0.01  # the sensor left out sees the motion


def test_a_translation_along_x_is_no_unseen_motion_for_either_lidar_output():
    """Both lidar outputs see it, so leaving one out does not hide it."""
    moved = MOVING + np.array([0.5, 0, 0, 0, 0, 0])
    for name in ("x", "d_a"):
        assert abs(model.measure(moved, (name,)) - model.measure(MOVING, (name,))).max() > 0.1
    with pytest.raises(ValueError, match="left_out"):
        observability.unseen_motion(MOVING, "psi", 0.1)
