"""Tests of agv.simulation: reproducibility, the truth's accuracy, the noise statistics."""

from dataclasses import replace

import numpy as np
import pytest

from agv import model
from agv.measurements import Measurements
from agv.scenario import Sensor, case_study, validation_cases
from agv.simulation import ATOL, RTOL, simulate

RUN_ARRAYS = ("t", "x", "u_nominal", "input_noise", "u_applied", "work", "x0_estimate")


@pytest.fixture(scope="module")
def case_runs():
    """Case-study runs with two seeds (derived model, default tolerances)."""
    scenario = case_study()
    return simulate(scenario, 1), simulate(scenario, 2)


@pytest.fixture(scope="module")
def straight_runs():
    straight = validation_cases()[0]
    return [simulate(straight, seed) for seed in (11, 12, 13)]


def _short_case(duration=3.0):
    return replace(case_study(), duration=duration)


def _same_run(a, b):
    for name in RUN_ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("times", "values"):
        np.testing.assert_array_equal(getattr(a.measurements, name), getattr(b.measurements, name))
    assert a.measurements.sensors.tolist() == b.measurements.sensors.tolist()


def _within_sigmas(estimate, expected, sigma, k=5.0):
    assert abs(estimate - expected) < k * sigma, (estimate, expected, sigma)


# Arguments ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "error", "field"),
    [
        (dict(seed=1.5), TypeError, "seed"),
        (dict(seed=None), TypeError, "seed"),
        (dict(seed=True), TypeError, "seed"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed=0, variant="printed"), ValueError, "variant"),
        (dict(seed=0, rtol=0.0), ValueError, "rtol"),
        (dict(seed=0, atol=-1e-9), ValueError, "atol"),
        (dict(seed=0, atol="1e-9"), TypeError, "atol"),
        (dict(seed=0, integrator="Euler"), ValueError, "integrator"),
    ],
)
def test_simulate_rejects_bad_arguments(kwargs, error, field):
    with pytest.raises(error, match=field):
        simulate(_short_case(0.1), **kwargs)


def test_simulate_rejects_non_scenario():
    with pytest.raises(TypeError, match="scenario"):
        simulate("case study", 0)


# Shapes and reproducibility -------------------------------------------------------------


def test_run_shapes_and_read_only(case_runs):
    run = case_runs[0]
    n = case_study().n_steps
    assert run.t.shape == (n + 1,)
    assert run.x.shape == (n + 1, 6)
    for name in ("u_nominal", "input_noise", "u_applied"):
        assert getattr(run, name).shape == (n, 2)
    assert run.work.shape == (n + 1,)
    assert run.x0_estimate.shape == (6,)
    assert isinstance(run.measurements, Measurements)
    for name in RUN_ARRAYS:
        assert not getattr(run, name).flags.writeable, name
    np.testing.assert_array_equal(run.u_applied, run.u_nominal + run.input_noise)
    np.testing.assert_array_equal(run.x[0], case_study().x0)
    assert run.work[0] == 0.0


def test_each_sensor_is_sampled_at_its_own_times(case_runs):
    scenario = case_study()
    stream = case_runs[0].measurements
    for sensor in scenario.sensors:
        times, values = stream.of(sensor.name)
        np.testing.assert_array_equal(times, sensor.sample_times(scenario.duration))
        assert np.all(np.isfinite(values))
    # 601 lidar instants carry x and d_a; the gyro's 301 are all on them; the encoder adds
    # the 376 - 76 instants that are not multiples of 0.4 s.
    assert len(stream) == 301 + 376 + 2 * 601
    assert sum(1 for _ in stream.groups()) == 601 + 376 - 76


def test_same_seed_gives_the_same_run_bit_for_bit():
    scenario = _short_case()
    _same_run(simulate(scenario, 7), simulate(scenario, 7))


def test_seed_sequence_is_accepted_and_left_untouched():
    scenario = _short_case()
    sequence = np.random.SeedSequence(7)
    _same_run(simulate(scenario, sequence), simulate(scenario, 7))
    assert sequence.n_children_spawned == 0


def test_different_seeds_give_different_runs(case_runs):
    a, b = case_runs
    for name in ("x", "input_noise", "x0_estimate"):
        assert not np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.measurements.values, b.measurements.values)


def test_streams_are_independent_of_the_other_sensors():
    # Dropping the encoder, and slowing the gyro, leaves the truth and the lidar noise alone.
    full = _short_case()
    sensors = (Sensor("phi_dot", 0.2, 9e-4), *full.sensors[2:])
    fewer = replace(full, sensors=sensors)
    a, b = simulate(full, 3), simulate(fewer, 3)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.x0_estimate, b.x0_estimate)
    for name in ("x", "d_a"):
        np.testing.assert_array_equal(a.measurements.of(name)[1], b.measurements.of(name)[1])


# The truth ------------------------------------------------------------------------------


def test_straight_case_drives_straight_with_constant_acceleration(straight_runs):
    # With psi = 0 the steering equation gives psi_ddot = 0, so by symmetry y, theta, psi
    # stay 0, and the drive equation reduces to (a rp^2 + Ipy) phi_ddot = tau_phi.
    run = straight_runs[0]
    p = run.scenario.params
    np.testing.assert_array_equal(run.x[:, 1:5], 0.0)
    alpha = 10.0 / (p.a * p.rp**2 + p.Ipy)
    np.testing.assert_allclose(run.x[:, 5], alpha * run.t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(run.x[:, 0], p.rp * alpha * run.t**2 / 2, rtol=1e-12, atol=1e-12)
    # The work of a constant torque is tau_phi * phi(t).
    np.testing.assert_allclose(run.work, 10.0 * alpha * run.t**2 / 2, rtol=1e-12, atol=1e-12)


def test_validation_cases_have_no_input_noise(straight_runs):
    np.testing.assert_array_equal(straight_runs[0].input_noise, 0.0)
    np.testing.assert_array_equal(straight_runs[0].u_applied, straight_runs[0].u_nominal)


def test_steering_pulse_starts_at_its_exact_edge():
    # Nothing steers before 0.58 s; over the 0.02 s from 0.58 to 0.6 s the pulse alone
    # accelerates the steering (psi_ddot ~ tau_psi / Ipz at psi = 0). An edge snapped to the
    # 0.05 s grid would give 0 or 2.5 times as much.
    steer = replace(validation_cases()[1], duration=0.65)
    run = simulate(steer, 0)
    assert run.t[11] == 0.55 and run.t[12] == 0.6
    assert run.x[11, 4] == 0.0
    expected = 0.05 * 0.02 / steer.params.Ipz
    np.testing.assert_allclose(run.x[12, 4], expected, rtol=1e-2)
    # The filters' view of the input is its value at the start of each step.
    assert run.u_nominal[11, 1] == 0.0
    assert run.u_nominal[12, 1] == 0.05


def test_halving_the_tolerances_moves_the_end_position_under_a_millimetre(case_runs):
    finer = simulate(case_study(), 1, rtol=RTOL / 2, atol=ATOL / 2)
    shift = np.hypot(*(finer.x[-1, :2] - case_runs[0].x[-1, :2]))
    assert shift < 1e-3


def test_an_implicit_integrator_agrees_on_the_end_position(case_runs):
    # Radau (implicit, order 5) shares nothing with DOP853 but the cuts. One micrometre is far
    # below any sensor's resolution, while a broken integration or a misplaced input edge
    # moves the end point by metres (the trajectory is very sensitive to the steering pulse).
    other = simulate(case_study(), 1, integrator="Radau", rtol=1e-10, atol=1e-10)
    shift = np.hypot(*(other.x[-1, :2] - case_runs[0].x[-1, :2]))
    assert shift < 1e-6


def _energy_residual(run):
    energy = model.kinetic_energy(run.x, run.scenario.params)
    return np.max(np.abs(energy - energy[0] - run.work)) / np.max(energy)


def test_derived_model_balances_kinetic_energy_and_work(case_runs):
    assert _energy_residual(case_runs[0]) < 1e-8


def test_report_model_does_not_balance_energy():
    run = simulate(case_study(), 1, variant="report")
    assert run.variant == "report"
    assert _energy_residual(run) > 1e-5


# Noise statistics -----------------------------------------------------------------------


def test_measurement_noise_has_the_sensor_variance(straight_runs):
    # In the straight case every sensor's truth is known in closed form, at any time.
    scenario = straight_runs[0].scenario
    p = scenario.params
    alpha = 10.0 / (p.a * p.rp**2 + p.Ipy)

    def truth(name, t):
        x = p.rp * alpha * t**2 / 2
        d_a = np.sqrt(x**2 + model.RANGE_SOFTENING**2)  # the model's softened range, y = 0
        return {"phi_dot": alpha * t, "psi": 0.0 * t, "x": x, "d_a": d_a}[name]

    residuals = {}
    for sensor in scenario.sensors:
        r = np.concatenate(
            [
                values - truth(sensor.name, times)
                for times, values in (run.measurements.of(sensor.name) for run in straight_runs)
            ]
        )
        n = r.size
        _within_sigmas(r.mean(), 0.0, np.sqrt(sensor.variance / n))
        _within_sigmas(r.var(ddof=1), sensor.variance, sensor.variance * np.sqrt(2 / (n - 1)))
        residuals[sensor.name] = r
    # x and d_a come from the same lidar at the same times, with independent noise.
    correlation = np.corrcoef(residuals["x"], residuals["d_a"])[0, 1]
    _within_sigmas(correlation, 0.0, 1 / np.sqrt(residuals["x"].size))


def test_input_noise_has_the_covariance_q(case_runs):
    noise = np.concatenate([run.input_noise for run in case_runs])
    q = case_study().input_noise_cov
    n = noise.shape[0]
    for i in range(2):
        _within_sigmas(noise[:, i].mean(), 0.0, np.sqrt(q[i, i] / n))
        _within_sigmas(noise[:, i].var(ddof=1), q[i, i], q[i, i] * np.sqrt(2 / (n - 1)))
    _within_sigmas(np.corrcoef(noise.T)[0, 1], 0.0, 1 / np.sqrt(n))


def test_initial_estimates_spread_as_p0():
    # The initial estimate needs no integration: draw it from many seeds of a one-step run.
    scenario = _short_case(0.05)
    errors = np.array([simulate(scenario, seed).x0_estimate for seed in range(300)])
    errors -= scenario.x0
    z = errors / np.sqrt(np.diag(scenario.P0))
    n = z.shape[0]
    for i in range(6):
        _within_sigmas(z[:, i].mean(), 0.0, 1 / np.sqrt(n))
        _within_sigmas(z[:, i].var(ddof=1), 1.0, np.sqrt(2 / (n - 1)))


def test_applied_pieces_split_the_steps_at_the_pulse_edges():
    run = simulate(_short_case(), 5)
    edges, inputs = run.applied_pieces()
    assert edges.size == run.t.size + 2 and {0.58, 1.84} <= set(edges.tolist())
    whole = np.isin(edges[:-1], run.t) & np.isin(edges[1:], run.t)
    steps = np.searchsorted(run.t, edges[:-1][whole])
    np.testing.assert_array_equal(inputs[whole], run.u_applied[steps])
    inside = np.flatnonzero(np.isin(edges, [0.58, 1.84]))
    np.testing.assert_allclose(inputs[inside, 1] - inputs[inside - 1, 1], [0.05, -0.05])


@pytest.fixture(scope="module")
def run_and_truth():
    run = simulate(_short_case(6.0), 3)
    return run, run.true_measurements


def test_sensor_truth_is_the_run_without_measurement_noise(run_and_truth):
    run, truth = run_and_truth
    np.testing.assert_array_equal(truth.times, run.measurements.times)
    assert truth.sensors.tolist() == run.measurements.sensors.tolist()
    for name in run.scenario.sensor_names:
        times, values = truth.of(name)
        on_grid = np.isin(times, run.t)
        expected = model.measure(run.x[np.isin(run.t, times)], [name])[:, 0]
        np.testing.assert_allclose(values[on_grid], expected, rtol=1e-14, atol=1e-140)
        assert on_grid.sum() >= times.size // 5


def test_sensor_noise_has_the_stated_spread(run_and_truth):
    run, truth = run_and_truth
    for sensor in run.scenario.sensors:
        noise = run.measurements.of(sensor.name)[1] - truth.of(sensor.name)[1]
        # 61 to 121 samples: the sample std of a normal sample is within 30 % of sigma
        # with probability far above 0.999
        assert abs(noise.std() / np.sqrt(sensor.variance) - 1) < 0.3, sensor.name
        assert abs(noise.mean()) < 4 * np.sqrt(sensor.variance / noise.size), sensor.name
