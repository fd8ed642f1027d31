"""Tests of the filter's model in agv.motion: local errors, the noise's one-step spread."""

from dataclasses import replace

import numpy as np
import pytest

from agv import model, motion, variations
from agv.scenario import Sensor, case_study, report_sensors
from agv.simulation import simulate


def _short_case(period=0.05, noise=True):
    """The case study's first 3 s (both pulse edges), the fastest sensor at ``period``."""
    sensors = tuple(
        Sensor(s.name, period, s.variance) if s.name == "x" else s for s in report_sensors()
    )
    case = replace(case_study(), duration=3.0, sensors=sensors)
    return case if noise else variations.without_input_noise(case)


@pytest.fixture(scope="module")
def run():
    return simulate(_short_case(), 2)


def test_pieces_and_held_input_agree_except_where_an_edge_cuts_the_step(run):
    errors = motion.local_errors(run, "rk4")
    np.testing.assert_array_equal(errors.t[errors.cut], [0.55, 1.8])  # 0.58 s and 1.84 s
    np.testing.assert_allclose(errors.held[~errors.cut], errors.pieces[~errors.cut], atol=1e-15)
    # With the step split at the edges RK4 is accurate; holding the input is not.
    assert np.abs(errors.pieces).max() < 1e-8
    assert np.abs(errors.held[errors.cut, 4]).min() > 1e-3


def test_held_input_error_is_the_missed_steering_impulse_over_ipz(run):
    # Ipz (theta_dot + psi_dot) changes by the steering impulse alone, so the error of the
    # held input in the wheel's yaw rate is the impulse the held pulse misses, over Ipz.
    params = run.scenario.params
    errors = motion.local_errors(run, "rk4")
    k = np.flatnonzero(errors.cut)
    held_state = run.x[k + 1] + errors.held[k]
    rate = model.continuous_dynamics(held_state, np.zeros(2), params)[:, 2] + held_state[:, 4]
    true_rate = model.continuous_dynamics(run.x[k + 1], np.zeros(2), params)[:, 2]
    true_rate += run.x[k + 1, 4]
    missed = np.array([0.05 * (0.60 - 0.58), -0.05 * (1.85 - 1.84)])  # truth minus held, N m s
    np.testing.assert_allclose(rate - true_rate, -missed / params.Ipz, rtol=1e-6)


def test_local_errors_shrink_at_each_methods_order():
    # Halving the step: Euler's local error falls by 2^2, RK4's by 2^5 (noise-free runs,
    # steps that no edge cuts, the spin rate's error, which is never near zero).
    medians = {}
    for period in (0.05, 0.025):
        run = simulate(_short_case(period, noise=False), 0)
        for method in ("euler", "rk4"):
            errors = motion.local_errors(run, method)
            late = (errors.t >= 2.0) & ~errors.cut
            medians[method, period] = np.median(np.abs(errors.held[late, 5]))
    assert np.log2(medians["euler", 0.05] / medians["euler", 0.025]) == pytest.approx(2, abs=0.3)
    assert np.log2(medians["rk4", 0.05] / medians["rk4", 0.025]) == pytest.approx(5, abs=0.5)


def test_noise_spread_matches_the_spread_of_exactly_integrated_draws(run):
    k = 40  # t = 2 s, after the pulse
    spread = motion.noise_spread(run)[k]
    w, x_next = motion.one_step_cloud(run.scenario, run.x[k], run.u_nominal[k], 4000, 11)
    assert w.shape == (4000, 2) and x_next.shape == (4000, 6)
    np.testing.assert_allclose(x_next.std(axis=0, ddof=1), spread, rtol=0.06)
    # The mean is the noise-free step, to within the draws' standard error.
    noise_free = model.discrete_step(
        run.x[k], run.u_nominal[k], np.zeros(2), run.scenario.dt, method="rk4"
    )
    assert np.all(np.abs(x_next.mean(axis=0) - noise_free) < 4 * spread / np.sqrt(4000))
    again = motion.one_step_cloud(run.scenario, run.x[k], run.u_nominal[k], 4000, 11)[1]
    np.testing.assert_array_equal(again, x_next)


def test_eulers_step_spreads_the_noise_only_into_the_rates(run):
    euler, rk4 = motion.noise_spread(run, "euler"), motion.noise_spread(run, "rk4")
    assert np.all(euler[:, :4] == 0) and np.all(euler[:, 4:] > 0)
    assert np.all(rk4[10:, 3] > 0)  # RK4: the steering angle feels the noise within the step
    np.testing.assert_allclose(euler[:, 4:], rk4[:, 4:], rtol=0.2)


def test_energy_balance_separates_the_two_sets_of_equations():
    case = replace(case_study(), duration=8.0)
    derived = motion.energy_balance(simulate(case, 0))
    printed = motion.energy_balance(simulate(case, 0, variant="report"))
    assert derived.largest_relative < 1e-12 and derived.final_relative < 1e-12
    assert printed.largest_relative > 1e-3
    assert derived.gained[0] == 0 and derived.work[0] == 0


def test_against_the_noise_rk4_is_exact_euler_is_not_and_holding_the_input_is_worst(simulated):
    """The case-study chapter's three claims, on its run (seed 0), against the noise's
    one-step spread (its median over the run, per state): RK4's local error with the step
    cut at the input's edges is under 0.1 of it in every state, Euler's above it in every
    state, and holding the input over the two cut steps misses by over 5 spreads of the
    steering rate there."""
    run = simulated.case_study(0)
    spread = motion.noise_spread(run)
    errors = {method: motion.local_errors(run, method) for method in ("euler", "rk4")}
    clean = ~errors["rk4"].cut
    median = np.median(spread, axis=0)
    largest = {m: np.abs(e.pieces[clean]).max(axis=0) / median for m, e in errors.items()}
    assert np.all(largest["rk4"] < 0.1), largest["rk4"]
    assert np.all(largest["euler"] > 1.0), largest["euler"]
    cut = errors["rk4"].cut
    assert np.all(np.abs(errors["rk4"].held[cut, 4]) > 5 * spread[cut, 4])
