"""Tests of agv.variations: scenario variants, noise-free sensor readings, the steering sweep."""

from dataclasses import replace

import numpy as np
import pytest

from agv import variations
from agv.motion import input_impulse, straight_line_motion
from agv.scenario import STEER, case_study
from agv.simulation import simulate


def _short_case(duration=3.0):
    return replace(case_study(), duration=duration)


def test_without_input_noise_applies_the_nominal_torques():
    case = _short_case()
    run = simulate(variations.without_input_noise(case), 4)
    assert np.all(run.input_noise == 0)
    np.testing.assert_array_equal(run.u_applied, run.u_nominal)
    assert np.any(case.input_noise_cov != 0), "the original scenario must keep its noise"


def test_scaled_steering_scales_tau_psi_only():
    case = case_study()
    scaled = variations.with_steering_scaled(case, 1.1)
    t = np.linspace(0.0, 30.0, 601)
    np.testing.assert_allclose(scaled.inputs(t)[:, 1], 1.1 * case.inputs(t)[:, 1], rtol=1e-15)
    np.testing.assert_array_equal(scaled.inputs(t)[:, 0], case.inputs(t)[:, 0])
    np.testing.assert_array_equal(scaled.input_noise_cov, case.input_noise_cov)
    assert case.inputs(1.0)[1] == STEER[2], "the original scenario must be unchanged"


def test_no_steering_drives_the_closed_form_straight_line():
    case = variations.with_steering_scaled(variations.without_input_noise(_short_case()), 0.0)
    run = simulate(case, 0)
    x, phi_dot = straight_line_motion(run.t, 10.0, case.params)
    np.testing.assert_allclose(run.x[:, 0], x, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(run.x[:, 5], phi_dot, rtol=1e-7, atol=1e-9)
    assert np.all(run.x[:, 1:5] == 0)


def test_held_inputs_move_the_pulse_edges_to_the_next_grid_point():
    case = case_study()
    held = variations.with_inputs_held(case)
    on_grid = held.inputs.edges(case.duration)
    assert np.all(np.isin(on_grid, case.grid))
    np.testing.assert_array_equal(held.inputs(case.grid[:-1]), case.inputs(case.grid[:-1]))
    t = np.array([0.59, 0.60, 1.84, 1.849, 1.85])
    np.testing.assert_array_equal(held.inputs(t)[:, 1], [0.0, 0.05, 0.05, 0.05, 0.0])
    np.testing.assert_array_equal(case.inputs(t)[:, 1], [0.05, 0.05, 0.0, 0.0, 0.0])


def test_holding_changes_the_truth_once_then_nothing():
    case = variations.without_input_noise(_short_case())
    held = variations.with_inputs_held(case)
    assert not np.array_equal(simulate(held, 0).x, simulate(case, 0).x)
    twice = variations.with_inputs_held(held)
    np.testing.assert_array_equal(simulate(twice, 0).x, simulate(held, 0).x)


def test_held_inputs_shorten_the_steering_impulse_by_a_step_fraction():
    case = case_study()
    start, end, amplitude = STEER
    held = variations.with_inputs_held(case).inputs
    impulse = input_impulse(held, case.duration)
    np.testing.assert_allclose(impulse, [10.0 * case.duration, amplitude * 1.25], rtol=1e-12)
    assert input_impulse(case.inputs, case.duration)[1] == pytest.approx(amplitude * (end - start))


def test_steering_sweep_end_points():
    case = _short_case()
    sweep = variations.steering_sweep(case, [1.0, 0.0, 1.05])
    reference = simulate(variations.without_input_noise(case), 0).x[-1, :2]
    np.testing.assert_array_equal(sweep.reference, reference)
    np.testing.assert_array_equal(sweep.states[0], sweep.reference_states)
    assert sweep.states.shape == (3, sweep.t.size, 6)
    np.testing.assert_allclose(sweep.percent, [0.0, -100.0, 5.0])
    assert sweep.distance[0] == 0
    x_straight, _ = straight_line_motion(case.duration, 10.0, case.params)
    np.testing.assert_allclose(sweep.end_points[1], [x_straight, 0.0], rtol=1e-7, atol=1e-9)
    assert sweep.distance[2] > 0


def test_steering_sweep_rejects_bad_factors():
    with pytest.raises(ValueError, match="factors"):
        variations.steering_sweep(_short_case(), [[1.0]])
    with pytest.raises(ValueError, match="factors"):
        variations.steering_sweep(_short_case(), [np.nan])
