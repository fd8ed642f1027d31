"""Errors, RMSE, NEES, chi-square bands and settling times."""

import numpy as np
import pytest

from agv import metrics, montecarlo


def test_angle_errors_are_taken_on_the_circle():
    truth = np.zeros((3, 6))
    estimate = np.zeros((3, 6))
    estimate[:, 2] = [2 * np.pi + 0.1, -2 * np.pi - 0.2, np.pi - 0.05]
    estimate[:, 0] = 2 * np.pi  # not an angle: kept
    error = metrics.errors(estimate, truth)
    np.testing.assert_allclose(error[:, 2], [0.1, -0.2, np.pi - 0.05], atol=1e-12)
    np.testing.assert_allclose(error[:, 0], 2 * np.pi)


def test_nees_of_a_diagonal_covariance_is_a_sum_of_squares_over_variances():
    rng = np.random.default_rng(0)
    error = rng.normal(size=(4, 5, 6))
    variances = rng.uniform(0.1, 2.0, size=(4, 5, 6))
    cov = variances[..., None] * np.eye(6)
    expected = np.sum(error**2 / variances, axis=-1)
    np.testing.assert_allclose(metrics.nees(error, cov), expected, rtol=1e-12)
    np.testing.assert_allclose(
        metrics.normalised_errors(error, cov).sum(axis=-1), expected, rtol=1e-12
    )


def test_nees_of_consistent_gaussian_errors_averages_to_the_dimension():
    rng = np.random.default_rng(1)
    root = rng.normal(size=(6, 6))
    cov = root @ root.T + np.eye(6)
    error = rng.multivariate_normal(np.zeros(6), cov, size=20000)[None]
    values = metrics.nees(error, np.broadcast_to(cov, (1, 20000, 6, 6)))
    assert abs(values.mean() - 6) < 0.1


def test_chi2_band_matches_the_tables():
    # chi-square with 6 dof: 2.5% and 97.5% quantiles 1.237 and 14.449 (standard tables).
    np.testing.assert_allclose(metrics.chi2_band(6, 1), [1.2373, 14.4494], atol=1e-4)
    # The average of N runs narrows around the dof.
    lower, upper = metrics.chi2_band(6, 500)
    assert 5.2 < lower < 6 < upper < 6.8
    with pytest.raises(ValueError, match="probability"):
        metrics.chi2_band(6, 10, probability=1.5)


def test_settling_time_is_when_the_error_stays_inside():
    t = np.linspace(0, 10, 11)
    error = np.zeros((11, 6))
    error[:4, 0] = 1.0  # outside up to t = 3
    error[7, 1] = -1.0  # outside once at t = 7
    error[10, 2] = 1.0  # outside at the end
    settled = metrics.settling_time(t, error, np.full(6, 0.5))
    assert settled[0] == 4.0 and settled[1] == 8.0 and np.isnan(settled[2])
    assert settled[3] == 0.0


def test_mismatched_shapes_are_refused():
    with pytest.raises(ValueError, match="grid"):
        metrics.errors(np.zeros((5, 6)), np.zeros((4, 6)))
    with pytest.raises(ValueError, match="estimate"):
        metrics.errors(np.zeros((5, 5)), np.zeros((5, 6)))
    with pytest.raises(ValueError, match="cov"):
        metrics.nees(np.zeros((5, 6)), np.zeros((5, 5, 5)))


PLAIN = {"method": "rk4", "timing": "exact", "components": 1, "gate": None}


def _short_scenario():
    from dataclasses import replace

    from agv.scenario import case_study

    return replace(case_study(), duration=2.0)


def test_monte_carlo_does_not_depend_on_chunks_or_workers():
    from agv.simulation import simulate_batch

    scenario = _short_scenario()
    configurations = {
        "EKF": montecarlo.Configuration("ekf", PLAIN),
        "RTS": montecarlo.Configuration("ekf", PLAIN, smooth=True),
        "UKF": montecarlo.Configuration("ukf", PLAIN),
    }
    one = montecarlo.monte_carlo(scenario, configurations, 6, 5, chunk=6, progress=False)
    split = montecarlo.monte_carlo(
        scenario, configurations, 6, 5, chunk=2, workers=2, progress=False
    )
    for name in configurations:
        np.testing.assert_allclose(split.errors[name], one.errors[name], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(split.nees[name], one.nees[name], rtol=1e-10)
    # The errors are those of the same runs filtered directly.
    batch = simulate_batch(scenario, np.random.SeedSequence(5).spawn(6), progress=False)
    from agv import filters

    direct = filters.ekf(batch.measurements, scenario, batch.x0_estimate, **PLAIN)
    np.testing.assert_allclose(one.errors["EKF"], metrics.errors(direct.x, batch.x), atol=1e-14)
    smoothed = filters.rts(direct)
    np.testing.assert_allclose(one.errors["RTS"], metrics.errors(smoothed.x, batch.x), atol=1e-14)
    assert one.nis["RTS"] is None and one.nis["EKF"].shape == direct.events.nis.shape
    np.testing.assert_allclose(one.nees_band(), metrics.chi2_band(6, 6))
    band = one.rmse_band("EKF")
    assert np.all(band[..., 0] <= one.rmse("EKF")) and np.all(one.rmse("EKF") <= band[..., 1])
    assert 0.0 <= one.nis_inside("EKF") <= 1.0 and 0.0 <= one.nees_inside("UKF", 1.0) <= 1.0


def test_monte_carlo_refuses_bad_arguments():
    scenario = _short_scenario()
    good = {"EKF": montecarlo.Configuration("ekf", PLAIN)}
    with pytest.raises(ValueError, match="runs"):
        montecarlo.monte_carlo(scenario, good, 0, 1)
    with pytest.raises(ValueError, match="configurations"):
        montecarlo.monte_carlo(scenario, {}, 3, 1)
    with pytest.raises(TypeError, match="configurations"):
        montecarlo.monte_carlo(scenario, {"EKF": "ekf"}, 3, 1)
    with pytest.raises(ValueError, match="filter"):
        montecarlo.Configuration("pf")
    with pytest.raises(ValueError, match="store"):
        montecarlo.Configuration("ekf", {"store": "all"})
