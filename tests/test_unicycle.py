"""The unicycle ranged to beacons: its flow, its Jacobians, its ranges."""

import itertools

import numpy as np
import pytest

from agv.unicycle import (
    RANGE_CALIBRATIONS,
    TURN_CALIBRATIONS,
    UnicycleRanges,
    sinc,
    sinc_derivative,
)

BEACONS = {"range_0": (3.0, 4.0), "range_1": (-5.0, 2.0), "range_5": (0.5, -7.0)}
STEP = 1e-6


CALIBRATIONS = list(itertools.product(RANGE_CALIBRATIONS, TURN_CALIBRATIONS))


def system(calibration=("none", "none")):
    ranges, turns = calibration
    return UnicycleRanges(
        BEACONS, 1.07, {"range_1": 0.3, "range_5": -0.2}, ranges, 0.02, -0.01, turns
    )


def states(model, count=6, seed=0):
    rng = np.random.default_rng(seed)
    pose = np.c_[rng.normal(0.0, 2.0, (count, 2)), rng.uniform(-np.pi, np.pi, count)]
    calibration = 1.0 + 0.1 * rng.normal(size=(count, model.state_size - 3))
    return np.c_[pose, calibration]


# Turn rates on both sides of the series' switch (|omega h / 2| = 1e-2 at h = 0.2, 2),
# through zero, and large.
TURNS = np.array([0.0, 1e-7, 0.0999, 0.1001, -0.3, 2.5])


def inputs(count=6, seed=1):
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(-1.0, 3.0, count), TURNS[:count]]


def central_difference(function, point, step=STEP):
    columns = []
    for i in range(point.shape[1]):
        delta = np.zeros_like(point)
        delta[:, i] = step
        columns.append((function(point + delta) - function(point - delta)) / (2 * step))
    return np.stack(columns, axis=-1)


def test_sinc_derivative_is_the_derivative_on_both_sides_of_its_series():
    a = np.array([-0.5, -1.0001e-2, -0.9999e-2, -1e-4, 0.0, 3e-3, 0.9999e-2, 1.0001e-2, 0.7])
    # The sinc itself, series inside and closed form outside, against numpy's.
    assert np.allclose(sinc(a), np.sinc(a / np.pi), rtol=1e-15, atol=0)
    numeric = (sinc(a + 1e-6) - sinc(a - 1e-6)) / 2e-6
    assert np.allclose(sinc_derivative(a), numeric, rtol=0, atol=1e-9)
    # And the series meets the closed form at the switch to round-off.
    left, right = sinc_derivative(np.array([0.01 - 1e-12, 0.01 + 1e-12]))
    assert abs(left - right) < 1e-12


@pytest.mark.parametrize("calibration", CALIBRATIONS)
@pytest.mark.parametrize("h", [0.2, 2.0])
def test_flow_jacobians_match_finite_differences(calibration, h):
    model = system(calibration)
    x, u = states(model), inputs()
    x_next, F, D = model.flow_jacobians(x, u, h)
    assert np.array_equal(x_next, model.flow(x, u, h))
    assert np.allclose(F, central_difference(lambda p: model.flow(p, u, h), x), atol=1e-8)
    assert np.allclose(D, central_difference(lambda p: model.flow(x, p, h), u), atol=1e-8)


def test_the_flow_is_exact_so_splitting_an_interval_changes_nothing():
    model = system(("scale", "bias and scale"))
    x, u = states(model), inputs()
    whole = model.flow(x, u, 1.3)
    split = model.flow(model.flow(model.flow(x, u, 0.2), u, 0.75), u, 0.35)
    assert np.allclose(split, whole, rtol=0, atol=1e-12)


def test_a_full_turn_comes_back_and_a_straight_line_is_straight():
    model = UnicycleRanges(BEACONS)
    x = np.array([[1.0, -2.0, 0.4]])
    circle = model.flow(x, np.array([[1.5, 2 * np.pi / 4.0]]), 4.0)
    assert np.allclose(circle[0, :2], x[0, :2], atol=1e-12)
    assert circle[0, 2] == pytest.approx(x[0, 2] + 2 * np.pi)
    line = model.flow(x, np.array([[2.0, 0.0]]), 3.0)
    assert np.allclose(line[0], [1.0 + 6.0 * np.cos(0.4), -2.0 + 6.0 * np.sin(0.4), 0.4])


def test_calibration_states_stay_constant():
    model = system(("biases", "bias and scale"))
    x = states(model)
    assert np.array_equal(model.flow(x, inputs(), 0.5)[:, 3:], x[:, 3:])


def test_ranges_are_scaled_distances_plus_biases():
    model = system()
    x = np.array([[0.0, 0.0, 1.0], [3.0, 4.0, 0.0]])
    z = model.measure(x, ("range_0", "range_1"))
    assert np.allclose(z[0], [1.07 * 5.0, 1.07 * np.hypot(5.0, 2.0) + 0.3])
    assert z[1, 0] == pytest.approx(0.0)
    # At the beacon itself the Jacobian stays finite.
    assert np.all(np.isfinite(model.measurement_jacobian(x, ("range_0",))))


@pytest.mark.parametrize("calibration", CALIBRATIONS)
def test_measurement_jacobian_matches_finite_differences(calibration):
    model = system(calibration)
    x = states(model)
    sensors = ("range_5", "range_0", "range_1", "range_0")  # a sensor twice at one time
    z, H = model.measure_and_jacobian(x, sensors)
    assert np.array_equal(z, model.measure(x, sensors))
    assert np.allclose(H, central_difference(lambda p: model.measure(p, sensors), x), atol=1e-8)


def test_a_calibration_state_takes_the_known_value_s_place():
    sensors = ("range_0", "range_1", "range_5")
    pose, u = states(system()), inputs()
    for ranges, biases in (("scale", {"range_1": 0.3}), ("biases", {"range_1": 0.3}),
                           ("bias", dict.fromkeys(BEACONS, 0.3))):  # fmt: skip
        for turns in TURN_CALIBRATIONS:
            known = UnicycleRanges(BEACONS, 1.07, biases, "none", 0.02, -0.01)
            model = UnicycleRanges(BEACONS, 1.07, biases, ranges, 0.02, -0.01, turns)
            extra = np.broadcast_to(
                model.calibration_values(), (pose.shape[0], model.state_size - 3)
            )
            x = np.c_[pose, extra]
            assert np.allclose(model.measure(x, sensors), known.measure(pose, sensors))
            assert np.allclose(model.flow(x, u, 0.7)[:, :3], known.flow(pose, u, 0.7))


def test_the_turn_calibration_corrects_the_odometry_s_turn_rate():
    model = UnicycleRanges(BEACONS, turn_bias=0.05, turn_scale=0.1)
    x = np.zeros((1, 3))
    assert model.flow(x, np.array([[1.0, 0.5]]), 2.0)[0, 2] == pytest.approx((1.1 * 0.5 + 0.05) * 2)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="no range sensor 'range_9'"):
        system().measure(np.zeros((1, 3)), ("range_9",))
    with pytest.raises(ValueError, match="range_calibration"):
        UnicycleRanges(BEACONS, range_calibration="drift")
    with pytest.raises(ValueError, match="turn_calibration"):
        UnicycleRanges(BEACONS, turn_calibration="slip")
    with pytest.raises(TypeError, match="turn_bias"):
        UnicycleRanges(BEACONS, turn_bias="0.1")
    with pytest.raises(ValueError, match="range_biases"):
        UnicycleRanges(BEACONS, range_biases={"range_7": 1.0})
    with pytest.raises(ValueError, match="range_scale"):
        UnicycleRanges(BEACONS, range_scale=0.0)
    with pytest.raises(ValueError, match="beacons"):
        UnicycleRanges({"range_0": (1.0, np.nan)})
    with pytest.raises(TypeError, match="beacons"):
        UnicycleRanges({})
