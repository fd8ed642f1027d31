"""Tests of agv.scenario: sensors, input profiles, scenarios and the report's cases."""

import math
from dataclasses import replace

import numpy as np
import pytest

from agv.params import VehicleParams
from agv.scenario import (
    InputProfile,
    Scenario,
    Sensor,
    case_study,
    multiples,
    report_sensors,
    validation_cases,
)


def _scenario(**changes):
    fields = dict(
        name="s",
        description="d",
        duration=1.0,
        inputs=InputProfile.pulses(1.0, ()),
        input_noise_cov=np.zeros((2, 2)),
        sensors=report_sensors(),
        x0=np.zeros(6),
        P0=np.eye(6),
    )
    fields.update(changes)
    return Scenario(**fields)


# Sensor ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(name="y", period=0.1, variance=1.0), "name"),
        (dict(name="x", period=0.0, variance=1.0), "period"),
        (dict(name="x", period=-0.1, variance=1.0), "period"),
        (dict(name="x", period=math.inf, variance=1.0), "period"),
        (dict(name="x", period=0.1, variance=0.0), "variance"),
        (dict(name="x", period=0.1, variance=math.nan), "variance"),
    ],
)
def test_sensor_rejects_bad_fields(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Sensor(**kwargs)


def test_sensor_rejects_non_numeric_period():
    with pytest.raises(TypeError, match="period"):
        Sensor("x", "0.1", 1.0)


def test_sample_times_are_integer_multiples_up_to_duration():
    times = Sensor("psi", 0.08, 4e-4).sample_times(30.0)
    k = np.arange(times.size)
    assert times[0] == 0.0
    # 30 / 0.08 = 375 exactly, so 376 samples; an accumulated sum would drift.
    assert times.size == 376
    assert times[-1] == 30.0
    np.testing.assert_allclose(times, k * 0.08, rtol=0, atol=1e-12)
    assert not times.flags.writeable


def test_sample_times_include_end_within_tolerance_only():
    assert Sensor("x", 0.1, 1.0).sample_times(0.3)[-1] == 0.3
    assert Sensor("x", 0.1, 1.0).sample_times(0.29)[-1] == pytest.approx(0.2)


def test_equal_instants_from_different_periods_are_equal_floats():
    # Raw float products k * period miss some of these coincidences (12 * 0.05 != 0.6).
    assert np.intersect1d(np.arange(601) * 0.05, np.arange(376) * 0.08).size < 76
    fast, slow = multiples(0.05, 30.0), multiples(0.08, 30.0)
    common = np.intersect1d(fast, slow)
    # The common instants are the multiples of lcm(0.05, 0.08) = 0.4: 0, 0.4, ..., 30.0 -> 76.
    assert common.size == 76
    assert 1.84 in set(slow)  # the end of the steering pulse is an encoder sample


# InputProfile ---------------------------------------------------------------------------


def test_pulses_have_exact_edges_and_superpose():
    profile = InputProfile.pulses(10.0, ((0.58, 1.84, 0.05), (1.0, 2.0, 0.02)))
    np.testing.assert_array_equal(profile.breakpoints, [0.0, 0.58, 1.0, 1.84, 2.0])
    t = np.array([0.0, 0.5799999, 0.58, 1.0, 1.8399999, 1.84, 2.0, 100.0])
    u = profile(t)
    assert u.shape == (8, 2)
    np.testing.assert_array_equal(u[:, 0], 10.0)
    np.testing.assert_allclose(u[:, 1], [0, 0, 0.05, 0.07, 0.07, 0.02, 0, 0], rtol=0, atol=1e-15)


def test_profile_call_broadcasts_over_time_shape():
    profile = InputProfile.pulses()
    assert profile(0.6).shape == (2,)
    assert profile(np.zeros((3, 4))).shape == (3, 4, 2)


@pytest.mark.parametrize(
    ("breakpoints", "values", "field"),
    [
        ([0.1, 1.0], np.zeros((2, 2)), "breakpoints"),
        ([0.0, 1.0, 1.0], np.zeros((3, 2)), "breakpoints"),
        ([0.0, 2.0, 1.0], np.zeros((3, 2)), "breakpoints"),
        ([], np.zeros((0, 2)), "breakpoints"),
        ([0.0, 1.0], np.zeros((3, 2)), "values"),
        ([0.0, 1.0], [[0, 0], [0, np.nan]], "values"),
    ],
)
def test_profile_rejects_bad_fields(breakpoints, values, field):
    with pytest.raises(ValueError, match=field):
        InputProfile(breakpoints, values)


def test_profile_rejects_negative_time_and_bad_pulse():
    with pytest.raises(ValueError, match="t must"):
        InputProfile.pulses()(-0.1)
    with pytest.raises(ValueError, match="tau_psi_pulses"):
        InputProfile.pulses(10.0, ((2.0, 1.0, 0.05),))


def test_profile_arrays_are_read_only():
    profile = InputProfile.pulses()
    with pytest.raises(ValueError):
        profile.values[0, 0] = 1.0


# Scenario -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "error", "field"),
    [
        (dict(duration=0.0), ValueError, "duration"),
        (dict(duration=1.02), ValueError, "duration"),
        (dict(inputs=[[10.0, 0.0]]), TypeError, "inputs"),
        (dict(input_noise_cov=np.eye(3)), ValueError, "input_noise_cov"),
        (dict(input_noise_cov=[[1.0, 0.5], [0.4, 1.0]]), ValueError, "input_noise_cov"),
        (dict(input_noise_cov=[[1.0, 2.0], [2.0, 1.0]]), ValueError, "input_noise_cov"),
        (dict(sensors=()), ValueError, "sensors"),
        (dict(sensors=("x",)), TypeError, "sensors"),
        (dict(sensors=(Sensor("x", 0.1, 1.0), Sensor("x", 0.2, 1.0))), ValueError, "sensors"),
        (dict(x0=np.zeros(5)), ValueError, "x0"),
        (dict(x0=np.full(6, np.inf)), ValueError, "x0"),
        (dict(P0=np.zeros((6, 6))), ValueError, "P0"),
        (dict(P0=np.triu(np.ones((6, 6)))), ValueError, "P0"),
        (dict(params="forklift"), TypeError, "params"),
        (dict(name=3), TypeError, "name"),
    ],
)
def test_scenario_rejects_bad_fields(changes, error, field):
    with pytest.raises(error, match=field):
        _scenario(**changes)


def test_scenario_accepts_zero_noise_and_freezes_arrays():
    scenario = _scenario()
    for name in ("input_noise_cov", "x0", "P0"):
        assert not getattr(scenario, name).flags.writeable
    with pytest.raises(AttributeError):
        scenario.duration = 2.0  # frozen


def test_scenario_copies_its_arrays():
    x0 = np.zeros(6)
    scenario = _scenario(x0=x0)
    x0[0] = 1.0
    assert scenario.x0[0] == 0.0


def test_grid_steps_by_shortest_period():
    scenario = _scenario(duration=0.4)
    assert scenario.dt == 0.05
    assert scenario.n_steps == 8
    np.testing.assert_array_equal(scenario.grid, multiples(0.05, 0.4))
    assert scenario.grid[-1] == 0.4


# The report's cases ---------------------------------------------------------------------


def test_case_study_matches_the_report():
    scenario = case_study()
    assert scenario.duration == 30.0
    assert scenario.dt == 0.05
    assert scenario.grid.size == 601
    periods = {s.name: (s.period, s.variance) for s in scenario.sensors}
    assert periods == {
        "phi_dot": (0.1, 9e-4),
        "psi": (0.08, 4e-4),
        "x": (0.05, 1e-4),
        "d_a": (0.05, 1e-4),
    }
    np.testing.assert_array_equal(scenario.input_noise_cov, np.diag([3.6e-3, 1e-6]))
    u = scenario.inputs(np.array([0.0, 0.57, 0.58, 1.0, 1.84, 15.0]))
    np.testing.assert_array_equal(u[:, 0], 10.0)
    np.testing.assert_array_equal(u[:, 1], [0, 0, 0.05, 0.05, 0, 0])
    np.testing.assert_array_equal(scenario.x0, np.zeros(6))
    std = np.array([0.05, 0.05, np.pi / 18, np.pi / 18, 0.05, 0.05])
    np.testing.assert_allclose(scenario.P0, np.diag(std**2), rtol=1e-15)
    assert scenario.params == VehicleParams()


def test_validation_cases_match_the_report():
    straight, steer, reverse = validation_cases()
    assert [c.name for c in (straight, steer, reverse)] == [
        "straight",
        "steer",
        "steer-reverse-torque",
    ]
    t = np.array([0.3, 1.0, 5.0, 14.29, 14.3, 15.9, 16.0, 29.0])
    np.testing.assert_array_equal(straight.inputs(t), np.tile([10.0, 0.0], (8, 1)))
    steering = [0, 0.05, 0, 0, -0.05, -0.05, 0, 0]
    np.testing.assert_array_equal(steer.inputs(t)[:, 1], steering)
    np.testing.assert_array_equal(reverse.inputs(t)[:, 1], steering)
    np.testing.assert_array_equal(steer.inputs(t)[:, 0], 10.0)
    np.testing.assert_array_equal(reverse.inputs(t)[:, 0], -10.0)
    for case in (straight, steer, reverse):
        assert case.duration == 30.0
        np.testing.assert_array_equal(case.input_noise_cov, 0.0)
        np.testing.assert_array_equal(case.P0, case_study().P0)
        assert case.sensor_names == ("phi_dot", "psi", "x", "d_a")
        assert case.description


def test_replace_revalidates():
    with pytest.raises(ValueError, match="duration"):
        replace(case_study(), duration=30.01)
