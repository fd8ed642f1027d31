"""Errors, RMSE, NEES, chi-square bands and settling times."""

import numpy as np
import pytest
from scipy.stats import chi2, norm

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
    # The average of N = 500 runs is chi2(3000) / 500; at 3000 dof the Wilson-Hilferty
    # approximation k (1 - 2 / (9 k) + z sqrt(2 / (9 k)))^3 of the quantile is within
    # 3e-7 of it (its error falls as 1 / k), so 1e-6 pins the band's dof and scaling.
    k, z = 3000, norm.ppf([0.025, 0.975])
    wilson_hilferty = k * (1 - 2 / (9 * k) + z * np.sqrt(2 / (9 * k))) ** 3 / 500
    np.testing.assert_allclose(metrics.chi2_band(6, 500), wilson_hilferty, rtol=1e-6)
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
    # The band of the NEES averaged over 6 runs holds chi2(36) / 6 with 95 %, 2.5 % a side.
    np.testing.assert_allclose(chi2.cdf(6 * one.nees_band(), 36), [0.025, 0.975], rtol=1e-9)
    # The RMSE's band: the sigmas for which 6 MSE / sigma^2, chi2(6), is at 97.5 % and 2.5 %.
    band = one.rmse_band("EKF")
    mse = one.rmse("EKF")[..., None] ** 2
    np.testing.assert_allclose(
        chi2.cdf(6 * mse / band**2, 6), np.broadcast_to([0.975, 0.025], band.shape), rtol=1e-9
    )


def test_the_fractions_inside_the_bands_count_the_times_inside():
    """Averages put inside or outside their bands by hand: the fractions are known."""
    t = np.linspace(0.0, 1.0, 11)
    nees = np.full((4, 11), 6.0)  # inside the band of 4 runs, chi2(24) / 4 in [3.1, 9.8]
    nees[:, [2, 7, 8]] = 20.0
    nis = np.ones((4, 5))  # one sample each: chi2(4) / 4 in [0.12, 2.79]
    nis[:, 4] = 9.0
    nis[:, 0] = 0.01
    outcome = montecarlo.MonteCarlo(
        None, 0, "fixed", t, np.zeros((4, 11, 6)), ("F",), {}, {}, {"F": nees}, {"F": nis},
        {"F": np.ones((4, 5), int)}, {"F": np.linspace(0.0, 1.0, 5)}, {}, 0.0,
    )  # fmt: skip
    assert outcome.nees_inside("F") == pytest.approx(8 / 11)
    assert outcome.nees_inside("F", after=0.65) == pytest.approx(2 / 4)
    assert outcome.nis_inside("F") == pytest.approx(3 / 5)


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
