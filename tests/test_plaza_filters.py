"""The Plaza runs through the book's own filters: the scenario they read, and what they find."""

import dataclasses

import numpy as np
import pytest

from agv import filters, learning, plaza, studies
from agv.filters.gaussian import wrap
from agv.unicycle import UnicycleRanges

NOISE = plaza.Noise(range_std=0.55, speed_density=4e-3, turn_density=1.5e-6)


@pytest.fixture(scope="module")
def run():
    return plaza.load("Plaza2")


def test_the_scenario_is_one_the_filters_read(run):
    model = UnicycleRanges(run.beacons, 1.07, turn_calibration="bias and scale")
    scenario = plaza.scenario(run, model, NOISE)
    assert isinstance(scenario, filters.FilterScenario)
    np.testing.assert_array_equal(scenario.grid, run.grid)
    np.testing.assert_array_equal(scenario.inputs(run.grid[:-1]), run.inputs)
    h = np.median(np.diff(run.grid))
    np.testing.assert_allclose(np.diag(scenario.input_noise_cov), [4e-3 / h, 1.5e-6 / h])
    assert [s.name for s in scenario.sensors] == list(run.beacons)
    assert all(s.variance == pytest.approx(0.55**2) for s in scenario.sensors)
    std = np.sqrt(np.diag(scenario.P0))
    np.testing.assert_allclose(std, [*plaza.START_STD[:1] * 2, plaza.START_STD[1], 0.02, 0.05])
    start = plaza.initial_estimate(run, model)
    np.testing.assert_allclose(start[:3], run.truth_at(np.array([0.0]))[0])
    np.testing.assert_array_equal(start[3:], [0.0, 0.0])
    with pytest.raises(ValueError, match="beacons"):
        plaza.scenario(run, UnicycleRanges({"range_0": (0.0, 0.0)}), NOISE)


def test_the_measurements_are_the_ranges_by_beacon(run):
    ranges = plaza.measurements(run)
    assert len(ranges) == run.range_values.size
    assert set(ranges.sensors) == set(run.beacons)


@pytest.fixture(scope="module")
def turn_truth(run):
    """The ground truth's heading against the odometry's over each interval: a line in
    (omega h, h) whose slope is 1 + k and intercept b."""
    steps = np.diff(np.unwrap(run.truth_at(run.grid)[:, 2]))
    h = np.diff(run.grid)
    (gain, bias), *_ = np.linalg.lstsq(np.c_[run.inputs[:, 1] * h, h], steps, rcond=None)
    return gain, bias


def test_the_filter_finds_the_turn_rate_calibration_the_ground_truth_shows(run, turn_truth):
    # The filter sees only the ranges.
    gain, bias = turn_truth
    model = UnicycleRanges(run.beacons, 1.07, turn_calibration="bias and scale")
    scenario, start = plaza.scenario(run, model, NOISE), plaza.initial_estimate(run, model)
    result = filters.ekf(plaza.measurements(run), scenario, start, system=model, **filters.PLAIN)
    found, std = result.x[-1, 3:], np.sqrt(np.diag(result.P[-1])[3:])
    assert abs(found[0] - bias) < 3 * std[0]
    assert abs(found[1] - (gain - 1)) < 3 * std[1]
    # And the path: far better than the odometry alone.
    dead = plaza.position_rmse(
        run, run.grid, plaza.dead_reckoning(run, UnicycleRanges(run.beacons))
    )
    assert plaza.position_rmse(run, result.t, result.x) < min(0.5, dead / 20)
    assert np.all(np.abs(wrap(result.x[:, 2] - run.truth_at(result.t)[:, 2])) < 0.3)
    # The summary says the same: its RMSE is position_rmse's, and with no gate nothing is
    # rejected; the NEES and NIS are means inside their intervals.
    summary = plaza.summary(run, result)
    assert summary["rmse"] == pytest.approx(plaza.position_rmse(run, result.t, result.x))
    assert summary["rejected"] == 0.0 and summary["largest"] > summary["rmse"]
    for key in ("nees", "nis"):
        mean, low, high = summary[key]
        assert 0 < low < mean < high


def test_the_batch_solution_from_dead_reckoning_finds_the_path(run, turn_truth):
    # GTSAM with the filters' scenario, the turn rate calibrated as the ground truth says,
    # started from the odometry alone: metres off at first, decimetres at the end.
    gain, bias = turn_truth
    model = UnicycleRanges(run.beacons, 1.07, turn_bias=bias, turn_scale=gain - 1)
    start = plaza.dead_reckoning(run, model)
    solution = plaza.batch_solution(run, model, NOISE, start)
    np.testing.assert_array_equal(solution.t, run.grid)
    assert plaza.position_rmse(run, run.grid, start) > 2
    assert plaza.position_rmse(run, solution.t, solution.x) < 0.5


def test_the_stored_plaza1_fit_is_a_maximum_along_its_flattest_direction():
    # The turn rate's noise density moves the likelihood least (the ranges see it only
    # through the heading's slow drift), so an optimiser that stops too early leaves it off
    # first: a fit stopped at a looser tolerance gained 9 log-units here by halving it.
    fit = studies.load_script("plaza_fits").stored_fit(studies.load("plaza_fits"), 0)
    assert (fit.run, fit.range_model) == ("Plaza1", "scale")
    run = plaza.load("Plaza1")
    for factor in (0.5, 2.0):
        noise = dataclasses.replace(fit.noise, turn_density=factor * fit.noise.turn_density)
        assert learning.log_likelihood(run, fit.system(run.beacons), noise) < fit.log_likelihood


def test_the_stored_scale_and_bias_fit_is_above_a_point_of_its_ridge():
    # A scale and a bias trade along a ridge; at the scale fit's optimum, where the nested
    # fit starts, a forward-difference gradient pointed off the ridge and the fit ended
    # where it started. A bias of 4 cm with the scale refitted by hand (1.06916) lies
    # higher than that start, so the stored fit must lie at least as high.
    study = studies.load("plaza_fits")
    stored_fit = studies.load_script("plaza_fits").stored_fit
    nested, larger = stored_fit(study, 0), stored_fit(study, 1)
    assert (nested.range_model, larger.range_model) == ("scale", "scale and bias")
    run = plaza.load("Plaza1")
    hand = UnicycleRanges(
        run.beacons, 1.06916, dict.fromkeys(run.beacons, 0.04), turn_calibration="bias and scale"
    )
    at_hand = learning.log_likelihood(run, hand, nested.noise)
    assert at_hand > nested.log_likelihood
    assert larger.log_likelihood >= at_hand
