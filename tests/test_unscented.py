"""The unscented transform's weights: the standard formulas and the report's text."""

import numpy as np
import pytest

from agv.unscented import sigma_points, unscented_transform, unscented_weights


def test_standard_weights_for_the_reports_augmented_state():
    # UKF_progetto.m, lines 65-74: alpha = 1, beta = 2, kappa = 0, n = 8.
    weights = unscented_weights(8)
    assert weights.lam == 0.0
    assert weights.spread == pytest.approx(np.sqrt(8))
    assert weights.mean[0] == 0.0
    assert weights.covariance[0] == pytest.approx(2.0)
    np.testing.assert_allclose(weights.mean[1:], 1 / 16)
    np.testing.assert_array_equal(weights.mean[1:], weights.covariance[1:])


def test_report_text_formulas_change_lambda_and_the_central_covariance_weight():
    weights = unscented_weights(8, form="report-text")
    assert weights.lam == pytest.approx(16.0)
    assert weights.mean[0] == pytest.approx(16 / 24)
    assert weights.covariance[0] == pytest.approx(16 / 24 + 1 + 1 + 2)


@pytest.mark.parametrize("form", ["standard", "report-text"])
@pytest.mark.parametrize(("alpha", "kappa"), [(1.0, 0.0), (0.5, 1.0), (1e-1, 3.0)])
def test_mean_weights_sum_to_one(form, alpha, kappa):
    assert unscented_weights(5, alpha, 2.0, kappa, form=form).mean.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("form", ["standard", "report-text"])
def test_a_linear_map_is_transformed_exactly(form):
    rng = np.random.default_rng(3)
    mean = rng.normal(size=4)
    root = rng.normal(size=(4, 4))
    cov = root @ root.T + np.eye(4)
    A, offset = rng.normal(size=(3, 4)), rng.normal(size=3)
    out_mean, out_cov = unscented_transform(
        mean, cov, lambda X: X @ A.T + offset, unscented_weights(4, form=form)
    )
    np.testing.assert_allclose(out_mean, A @ mean + offset, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out_cov, A @ cov @ A.T, rtol=1e-10, atol=1e-12)


def test_sigma_points_have_the_gaussians_mean_and_covariance():
    weights = unscented_weights(3, 0.7, 2.0, 1.0)
    cov = np.array([[2.0, 0.3, 0.0], [0.3, 1.0, -0.2], [0.0, -0.2, 0.5]])
    points = sigma_points([1.0, -2.0, 0.5], cov, weights)
    assert points.shape == (7, 3)
    np.testing.assert_allclose(weights.mean @ points, [1.0, -2.0, 0.5])
    deviations = points[1:] - points[0]
    np.testing.assert_allclose(weights.mean[1:] * deviations.T @ deviations, cov)


def test_beta_two_captures_the_variance_of_a_squared_gaussian():
    # x ~ N(0, 1): E[x^2] = 1 and Var[x^2] = 2; the standard weights get both with n = 1.
    def square(points):
        return points**2

    mean, var = unscented_transform([0.0], [[1.0]], square, unscented_weights(1))
    assert mean[0] == pytest.approx(1.0)
    assert var[0, 0] == pytest.approx(2.0)
    _, var_text = unscented_transform(
        [0.0], [[1.0]], square, unscented_weights(1, form="report-text")
    )
    assert var_text[0, 0] != pytest.approx(2.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(n=0), "n must"),
        (dict(n=2.5), "n must"),
        (dict(n=True), "n must"),
        (dict(n=3, form="text"), "form"),
        (dict(n=3, alpha=1e-3, kappa=-3.0), "n \\+ lambda"),
    ],
)
def test_bad_arguments_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        unscented_weights(**kwargs)


def test_sigma_points_reject_a_mean_of_the_wrong_size():
    with pytest.raises(ValueError, match="mean"):
        sigma_points([0.0, 0.0], np.eye(2), unscented_weights(3))


def test_the_report_texts_weights_are_the_standard_ones_with_beta_4_and_kappa_16():
    """The UKF chapter's claim: lambda = alpha^2 (n + kappa) - n = 16 with alpha = 1 and
    kappa = 16, and the text's central covariance weight lambda / (n + lambda) + 4 is
    the standard one's with 1 - alpha^2 + beta = 4."""
    text = unscented_weights(8, form="report-text")
    standard = unscented_weights(8, 1.0, 4.0, 16.0)
    assert text.lam == standard.lam
    np.testing.assert_allclose(text.mean, standard.mean, rtol=0, atol=1e-15)
    np.testing.assert_allclose(text.covariance, standard.covariance, rtol=0, atol=1e-15)
