"""Tests of agv.motion: crossings, reversals, the summary and the closed-form straight line."""

import itertools

import numpy as np
import peers
import pytest
from scipy.integrate import solve_ivp

from agv import motion
from agv.params import VehicleParams
from agv.scenario import InputProfile, validation_cases


@pytest.fixture(scope="module")
def runs(simulated):
    return {
        "straight": simulated.validation(0, 0),
        "steer": simulated.validation(1, 0),
        "steer-reverse-torque": simulated.validation(2, 0),
        "case-study": simulated.case_study(0),
    }


def test_crossings_of_a_sine_are_its_roots():
    t = np.linspace(0.1, 10.0, 2001)
    crossings = motion.crossing_times(t, np.sin(t))
    np.testing.assert_allclose(crossings, np.pi * np.arange(1, 4), atol=1e-5)


def test_crossings_of_a_level_and_in_both_directions():
    t = np.arange(5.0)
    signal = np.array([0.0, 2.0, 4.0, 2.0, 0.0])
    np.testing.assert_allclose(motion.crossing_times(t, signal, level=3.0), [1.5, 2.5])


def test_samples_on_the_level():
    t = np.arange(7.0)
    # starts on the level (no crossing), crosses through a run of zeros at t=2, touches at t=5
    signal = np.array([0.0, 1.0, 0.0, 0.0, -1.0, 0.0, -2.0])
    np.testing.assert_array_equal(motion.crossing_times(t, signal), [2.0])
    assert motion.crossing_times(t, np.zeros(7)).size == 0


@pytest.mark.parametrize(
    ("t", "signal"),
    [
        (np.arange(3.0), np.ones(4)),
        (np.array([0.0, 1.0, 1.0]), np.ones(3)),
        (np.arange(3.0), np.array([1.0, np.nan, 1.0])),
    ],
)
def test_bad_crossing_input(t, signal):
    with pytest.raises(ValueError):
        motion.crossing_times(t, signal)


def test_reversal_times_from_arrays_and_argument_checks(runs):
    t = np.linspace(0.0, 5.0, 2001)
    np.testing.assert_allclose(motion.reversal_times(t, np.cos(t)), [np.pi / 2, 3 * np.pi / 2],
                               atol=1e-6)  # fmt: skip
    run = runs["steer"]
    with pytest.raises(ValueError, match="speed"):
        motion.reversal_times(run, run.speed)
    with pytest.raises(ValueError, match="speed"):
        motion.reversal_times(run.t)


def test_straight_run_never_reverses(runs):
    run = runs["straight"]
    assert motion.first_reversal(run) is None
    summary = motion.summarize(run)
    assert summary.reversals == 0
    assert summary.psi_quarter_turn is None
    assert not summary.phi_dot_reverses
    assert summary.top_speed_time == run.t[-1]
    assert summary.top_speed > 0


def test_steer_reverses_by_the_steering_running_away(runs):
    """The case-2 reversal: psi passes pi/2 while the wheel keeps spinning forward."""
    run = runs["steer"]
    summary = motion.summarize(run)
    # The time psi passes pi/2, from the equations of motion typed by hand
    # (benchmarks/peers.py) integrated to 1e-11: the speed's zero, interpolated between
    # grid samples 0.05 s apart, is within 1e-3 s of it (measured: 2e-4 s).
    assert summary.first_reversal == pytest.approx(quarter_turn(validation_cases()[1]), abs=1e-3)
    # cos(psi) changes sign exactly when |psi| passes pi/2 (phi_dot > 0 after the start)
    assert summary.psi_quarter_turn == pytest.approx(summary.first_reversal, abs=1e-3)
    assert not summary.phi_dot_reverses
    assert np.all(run.x[1:, 5] > 0)
    assert summary.reversals == 1
    assert np.all(run.speed[run.t > summary.first_reversal] < 0)


def quarter_turn(scenario, until=10.0):
    """When |psi| first reaches pi/2 under the hand-typed equations, integrated piece by
    piece between the input's edges with an event on the crossing."""
    dynamics = peers.HandDynamics(scenario.params)
    edges = scenario.inputs.breakpoints
    cuts = np.concatenate([[0.0], edges[(edges > 0) & (edges < until)], [until]])

    def crossing(_, x):
        return abs(x[3]) - np.pi / 2

    crossing.terminal = True
    x = np.asarray(scenario.x0, dtype=float)
    for start, end in itertools.pairwise(cuts):
        u = scenario.inputs(start)
        solution = solve_ivp(lambda _, x, u=u: dynamics.f(x, u), (start, end), x,
                             method="DOP853", rtol=1e-11, atol=1e-12, events=crossing)  # fmt: skip
        if solution.t_events[0].size:
            return float(solution.t_events[0][0])
        x = solution.y[:, -1]
    raise AssertionError(f"psi does not reach pi/2 before {until} s")


def test_reverse_torque_drives_backwards_without_reversing(runs):
    run = runs["steer-reverse-torque"]
    summary = motion.summarize(run)
    assert summary.first_reversal is None
    assert summary.top_speed < 0
    assert summary.psi_max < np.pi / 2


def test_case_study_reversal_matches_its_speed(runs):
    run = runs["case-study"]
    reversal = motion.first_reversal(run)
    k = np.searchsorted(run.t, reversal)
    assert run.speed[k - 1] > 0 > run.speed[k]
    time, speed = motion.top_speed(run)
    assert abs(speed) == pytest.approx(np.abs(run.speed).max())
    assert run.speed[np.searchsorted(run.t, time)] == speed


@pytest.mark.parametrize("tau_phi", [10.0, -3.0])
def test_straight_line_motion_solves_the_drive_equation(tau_phi):
    params = VehicleParams(wheel_inertia="disc")
    t = np.linspace(0.0, 5.0, 11)
    x, phi_dot = motion.straight_line_motion(t, tau_phi, params)
    np.testing.assert_allclose(np.gradient(x, t, edge_order=2), params.rp * phi_dot, atol=1e-12)
    phi_ddot = np.gradient(phi_dot, t)
    np.testing.assert_allclose((params.a * params.rp**2 + params.Ipy) * phi_ddot, tau_phi)
    assert x[0] == 0.0 and phi_dot[0] == 0.0


def test_simulator_matches_the_straight_line(runs):
    run = runs["straight"]
    x, phi_dot = motion.straight_line_motion(run.t, 10.0)
    np.testing.assert_allclose(run.x[:, 0], x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(run.x[:, 5], phi_dot, rtol=0, atol=1e-8)
    np.testing.assert_array_equal(run.x[:, 1:5], 0.0)


def test_input_impulse_of_pulses():
    inputs = InputProfile.pulses(2.0, ((1.0, 3.0, 0.5), (2.0, 4.0, -1.0)))
    t = np.array([0.0, 1.0, 2.5, 3.5, 10.0])
    expected_psi = [0.0, 0.0, 0.75 - 0.5, 1.0 - 1.5, 1.0 - 2.0]
    np.testing.assert_allclose(motion.input_impulse(inputs, t), np.c_[2.0 * t, expected_psi])
    assert motion.input_impulse(inputs, 2.5).shape == (2,)
    with pytest.raises(ValueError):
        motion.input_impulse(inputs, -1.0)


@pytest.mark.parametrize("variant", ["derived", "report"])
@pytest.mark.parametrize("case", [1, 2])
def test_wheel_yaw_rate_is_the_steering_impulse(case, variant, simulated):
    """The first integral of the steering equation, along the simulated truth."""
    scenario = validation_cases()[case]
    run = simulated.validation(case, 0, variant)
    expected = motion.input_impulse(scenario.inputs, run.t)[:, 1] / scenario.params.Ipz
    np.testing.assert_allclose(motion.wheel_yaw_rate(run), expected, rtol=0, atol=1e-7)
    assert np.ptp(expected) > 0.2
