"""Conditioning a Gaussian, and the EKF's and UKF's Gaussians for a measurement.

The conditional is checked against three independent routes: the bivariate formulas in
terms of correlation, the information form of the Kalman update, and the ratio of the
joint and marginal densities (scipy). The approximations are checked where their answer
is known in closed form.
"""

import numpy as np
import pytest
from scipy import stats

from agv import conditioning
from agv.unscented import unscented_weights


def random_cov(rng, n):
    root = rng.normal(size=(n, n))
    return root @ root.T + n * np.eye(n)


def test_the_bivariate_conditional_has_the_textbook_moments():
    """E[x | z] = m_x + rho s_x / s_z (z - m_z), Var = s_x^2 (1 - rho^2)."""
    s_x, s_z, rho = 2.0, 0.5, -0.6
    cov = [[s_x**2, rho * s_x * s_z], [rho * s_x * s_z, s_z**2]]
    mean, var = conditioning.condition([1.0, 3.0], cov, [1], [3.4])
    assert mean[0] == pytest.approx(1.0 + rho * s_x / s_z * 0.4)
    assert var[0, 0] == pytest.approx(s_x**2 * (1 - rho**2))


def test_conditioning_on_a_linear_measurement_is_the_information_form():
    rng = np.random.default_rng(1)
    P, R = random_cov(rng, 4), random_cov(rng, 2)
    H, m, z = rng.normal(size=(2, 4)), rng.normal(size=4), rng.normal(size=2)
    joint = conditioning.linear_joint(m, P, H, R)
    mean, cov = conditioning.condition(*joint, [4, 5], z)
    information = np.linalg.inv(P) + H.T @ np.linalg.solve(R, H)
    expected_cov = np.linalg.inv(information)
    expected_mean = expected_cov @ (np.linalg.solve(P, m) + H.T @ np.linalg.solve(R, z))
    np.testing.assert_allclose(cov, expected_cov, rtol=1e-10)
    np.testing.assert_allclose(mean, expected_mean, rtol=1e-10)


def test_the_conditional_density_is_the_joint_over_the_marginal():
    rng = np.random.default_rng(2)
    cov, mean = random_cov(rng, 5), rng.normal(size=5)
    observed = np.array([3, 0])
    value = rng.normal(size=2)
    post_mean, post_cov = conditioning.condition(mean, cov, observed, value)
    rest = np.array([1, 2, 4])
    for point in rng.normal(size=(3, 3)):
        full = np.empty(5)
        full[rest], full[observed] = point, value
        joint = stats.multivariate_normal(mean, cov).logpdf(full)
        marginal = stats.multivariate_normal(mean[observed], cov[np.ix_(observed, observed)])
        conditional = stats.multivariate_normal(post_mean, post_cov).logpdf(point)
        assert joint - marginal.logpdf(value) == pytest.approx(conditional, rel=1e-10)


def test_conditioning_twice_is_conditioning_once_on_both():
    rng = np.random.default_rng(3)
    cov, mean = random_cov(rng, 4), rng.normal(size=4)
    both = conditioning.condition(mean, cov, [2, 3], [0.3, -1.0])
    first = conditioning.condition(mean, cov, [3], [-1.0])  # leaves components 0, 1, 2
    second = conditioning.condition(*first, [2], [0.3])
    np.testing.assert_allclose(second[0], both[0], rtol=1e-12)
    np.testing.assert_allclose(second[1], both[1], rtol=1e-12)


def test_condition_names_what_is_wrong():
    cov = np.eye(3)
    with pytest.raises(ValueError, match="observed"):
        conditioning.condition(np.zeros(3), cov, [3], [0.0])
    with pytest.raises(ValueError, match="observed"):
        conditioning.condition(np.zeros(3), cov, [1, 1], [0.0, 0.0])
    with pytest.raises(ValueError, match="value"):
        conditioning.condition(np.zeros(3), cov, [1], [0.0, 1.0])
    with pytest.raises(ValueError, match="cov"):
        conditioning.condition(np.zeros(3), np.eye(2), [1], [0.0])
    with pytest.raises(ValueError, match="symmetric"):
        conditioning.condition(np.zeros(2), [[1.0, 0.5], [0.0, 1.0]], [1], [0.0])
    with pytest.raises(ValueError, match="positive definite"):
        conditioning.condition(np.zeros(2), np.diag([1.0, 0.0]), [1], [0.0])
    with pytest.raises(ValueError, match="R"):
        conditioning.linear_joint(np.zeros(2), np.eye(2), np.ones((1, 2)), np.eye(2))


def square(points):
    return points**2


def test_the_linearised_joint_uses_the_tangent_at_the_mean():
    """z = x^2 + v, x ~ N(m, s^2): the tangent gives E z = m^2, Var z = (2m)^2 s^2 + R."""
    m, s2, R = 1.5, 0.2, 0.1
    mean, cov = conditioning.linearised_joint(
        [m], [[s2]], square, lambda points: 2 * points[:, :, None], [[R]]
    )
    np.testing.assert_allclose(mean, [m, m**2])
    np.testing.assert_allclose(cov, [[s2, 2 * m * s2], [2 * m * s2, 4 * m**2 * s2 + R]])


def test_the_unscented_joint_gets_the_mean_of_a_square_right():
    """For a scalar x the report's weights put the points at m and m +/- s, with weights
    0, 1/2, 1/2: E x^2 = m^2 + s^2 exactly, where the tangent says m^2."""
    m, s2, R = 1.5, 0.2, 0.1
    mean, cov = conditioning.unscented_joint([m], [[s2]], square, [[R]])
    assert mean[1] == pytest.approx(m**2 + s2)
    # Its cross-covariance is exact too: Cov(x, x^2) = 2 m s^2 for a Gaussian.
    assert cov[0, 1] == pytest.approx(2 * m * s2)


@pytest.mark.parametrize("alpha", [1.0, 0.5, 1e-2])
def test_both_approximations_are_exact_for_a_linear_measurement(alpha):
    rng = np.random.default_rng(4)
    P, R = random_cov(rng, 3), random_cov(rng, 2)
    H, m, c = rng.normal(size=(2, 3)), rng.normal(size=3), rng.normal(size=2)
    exact = conditioning.linear_joint(m, P, H, R, c)
    linear = lambda points: points @ H.T + c  # noqa: E731
    tangent = lambda points: np.broadcast_to(H, (points.shape[0], 2, 3))  # noqa: E731
    weights = unscented_weights(3, alpha=alpha)
    for approximate in (
        conditioning.linearised_joint(m, P, linear, tangent, R),
        conditioning.unscented_joint(m, P, linear, R, weights),
    ):
        np.testing.assert_allclose(approximate[0], exact[0], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(approximate[1], exact[1], rtol=1e-8, atol=1e-10)


def test_the_grid_posterior_of_a_linear_measurement_is_the_gaussian_conditional():
    prior_mean, prior_var, R, z = 0.2, 0.3, 0.05, 0.9
    grid = np.linspace(-3.0, 3.0, 4001)
    density = conditioning.grid_posterior(grid, prior_mean, prior_var, lambda g: 2 * g, R, z)
    joint = conditioning.linear_joint([prior_mean], [[prior_var]], [[2.0]], [[R]])
    mean, var = conditioning.condition(*joint, [1], [z])
    expected = conditioning.gaussian_density(grid, mean[0], var[0, 0])
    np.testing.assert_allclose(density, expected, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="grid"):
        conditioning.grid_posterior(grid[::-1], prior_mean, prior_var, np.abs, R, z)
    with pytest.raises(ValueError, match="noise_variance"):
        conditioning.grid_posterior(grid, prior_mean, prior_var, np.abs, 0.0, z)


def test_the_grid_divergence_of_two_gaussians_is_the_closed_form():
    # KL(N(m1, s1^2) || N(m2, s2^2)) = log(s2 / s1) + (s1^2 + (m1 - m2)^2) / (2 s2^2) - 1/2
    grid = np.linspace(-6.0, 6.0, 6001)
    for (m1, s1), (m2, s2) in (((0.0, 0.5), (0.3, 1.2)), ((0.4, 1.0), (-0.2, 0.4))):
        p = conditioning.gaussian_density(grid, m1, s1**2)
        expected = np.log(s2 / s1) + (s1**2 + (m1 - m2) ** 2) / (2 * s2**2) - 0.5
        assert conditioning.grid_divergence(grid, p, m2, s2**2) == pytest.approx(expected, rel=1e-6)
        assert conditioning.grid_divergence(grid, p, m1, s1**2) == pytest.approx(0.0, abs=1e-9)


def test_the_grid_divergence_is_smallest_for_the_density_s_own_moments():
    # A density with two peaks: the Gaussian with its mean and variance beats shifted and
    # rescaled ones, and a zero of the density adds nothing.
    grid = np.linspace(-4.0, 4.0, 4001)
    p = conditioning.gaussian_density(grid, -1.0, 0.2) + conditioning.gaussian_density(
        grid, 1.0, 0.2
    )
    p[np.abs(grid) > 3.5] = 0.0
    p /= np.trapezoid(p, grid)
    mean = np.trapezoid(grid * p, grid)
    var = np.trapezoid((grid - mean) ** 2 * p, grid)
    best = conditioning.grid_divergence(grid, p, mean, var)
    assert np.isfinite(best) and best > 0
    for other in ((mean + 0.2, var), (mean, 0.7 * var), (mean, 1.4 * var)):
        assert conditioning.grid_divergence(grid, p, *other) > best
    with pytest.raises(ValueError, match="variance"):
        conditioning.grid_divergence(grid, p, mean, 0.0)
    with pytest.raises(ValueError, match="density"):
        conditioning.grid_divergence(grid, -p, mean, var)
    with pytest.raises(ValueError, match="grid"):
        conditioning.grid_divergence(grid[::-1], p, mean, var)
