"""The bound and observability figures draw what they are given."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import metrics, plotting

T = np.linspace(0.0, 3.0, 7)


def _lines(ax, label):
    return [line for line in ax.lines if line.get_label() == label]


def test_bound_figure_draws_each_rmse_and_each_bound_per_state():
    rmse = np.ones((7, 6)) * np.arange(1.0, 7.0)
    bound = 0.5 * rmse
    band = np.stack([0.4 * rmse, 0.6 * rmse], axis=-1)
    figure = plotting.bound_figure(
        T, {"EKF": rmse}, {"bound": bound, "other": 0.1 * rmse}, band=("runs", band),
        states=(1, 2),
    )  # fmt: skip
    assert len(figure.axes) == 2
    for ax, state in zip(figure.axes, (1, 2), strict=True):
        np.testing.assert_allclose(_lines(ax, "EKF")[0].get_ydata(), state + 1.0)
        np.testing.assert_allclose(_lines(ax, "bound")[0].get_ydata(), 0.5 * (state + 1.0))
        np.testing.assert_allclose(_lines(ax, "other")[0].get_ydata(), 0.1 * (state + 1.0))
        assert len(ax.collections) == 1  # the band
        assert ax.get_yscale() == "log" and ax.get_xlabel() == "time [s]"
        assert ax.get_ylabel() == plotting.STATE_LABELS[state]
    ekf, bound_line = _lines(figure.axes[0], "EKF")[0], _lines(figure.axes[0], "bound")[0]
    assert ekf.get_color() == plotting.COLORS["ekf"]
    assert bound_line.get_color() == plotting.COLORS["bound"] and bound_line.get_linestyle() == "--"
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert set(labels) == {"EKF", "bound", "other", "runs"}
    with pytest.raises(ValueError, match="shape"):
        plotting.bound_figure(T, {"EKF": rmse[:3]}, {})
    with pytest.raises(ValueError, match="states"):
        plotting.bound_figure(T, {}, {"bound": bound}, states=(6,))
    plt.close(figure)
    six = plotting.bound_figure(T, {}, {"bound": bound})
    assert len(six.axes) == 6
    plt.close(six)


def test_efficiency_figure_draws_the_ratios_with_the_bound_the_target_and_the_floor():
    ratios = np.ones((7, 6)) * np.arange(1.0, 7.0)
    figure = plotting.efficiency_figure(T, {"UKF": ratios}, target=1.25, floor=0.9)
    assert len(figure.axes) == 6
    for state, ax in enumerate(figure.axes):
        np.testing.assert_allclose(_lines(ax, "UKF")[0].get_ydata(), state + 1.0)
        np.testing.assert_allclose(_lines(ax, "the bound")[0].get_ydata(), 1.0)
        np.testing.assert_allclose(_lines(ax, "target 1.25")[0].get_ydata(), 1.25)
        np.testing.assert_allclose(_lines(ax, "Monte Carlo floor")[0].get_ydata(), 0.9)
        assert ax.get_ylabel().startswith("RMSE / bound") and "[-]" in ax.get_ylabel()
    assert _lines(figure.axes[0], "UKF")[0].get_color() == plotting.COLORS["ukf"]
    plt.close(figure)
    plain = plotting.efficiency_figure(T, {"UKF": ratios}, states=(0, 1, 2))
    assert len(plain.axes) == 3
    labels = {line.get_label() for line in plain.axes[0].lines}
    assert "target 1.25" not in labels and "Monte Carlo floor" not in labels
    plt.close(plain)


def test_observability_figure_draws_singular_values_and_normalised_errors():
    smallest = np.array([0.0, 1e-8, 1e-4, 1e-2, 0.1, 1.0, 2.0])
    condition = np.array([np.inf, 1e9, 1e5, 1e3, 50.0, 10.0, 5.0])
    normalised = np.ones((7, 6)) * np.arange(1.0, 7.0)
    figure = plotting.observability_figure(
        T, {"truth": smallest}, {"truth": condition}, {"EKF": normalised}, band=(0.8, 1.2)
    )
    (sv, errors_y), (cond, errors_theta) = np.reshape(figure.axes, (2, 2))
    drawn = _lines(sv, "truth")[0].get_ydata()
    assert np.isnan(drawn[0])  # a zero has no place on a logarithmic axis
    np.testing.assert_allclose(drawn[1:], smallest[1:])
    assert np.isnan(_lines(cond, "truth")[0].get_ydata()[0])
    np.testing.assert_allclose(_lines(errors_y, "EKF")[0].get_ydata(), 2.0)  # y
    np.testing.assert_allclose(_lines(errors_theta, "EKF")[0].get_ydata(), 3.0)  # theta
    assert len(errors_y.patches) == 1  # the band
    assert "singular value" in sv.get_ylabel() and "condition" in cond.get_ylabel()
    assert "P_{yy}" in errors_y.get_ylabel() and r"\theta" in errors_theta.get_ylabel()
    assert cond.get_xlabel() == "time [s]"
    plt.close(figure)


def test_wrong_sign_fraction_counts_the_runs_far_from_zero_with_the_other_sign():
    truth = np.array([[0.1, 0.1], [-0.2, -0.2], [0.001, 0.3], [0.5, 0.5]])
    estimate = np.array([[-0.1, 0.1], [0.2, -0.1], [-0.001, 0.3], [0.4, 0.5]])
    # At the first time 3 runs are far from 0 and 2 of them have the wrong sign.
    np.testing.assert_allclose(metrics.wrong_sign_fraction(truth, estimate, 0.01), [2 / 3, 0])
    assert np.isnan(metrics.wrong_sign_fraction(truth, estimate, 1.0)).all()
    figure = plotting.wrong_sign_figure(
        np.array([0.0, 1.0]), truth, {"GS9-EKF": estimate}, threshold=0.01
    )
    ax = figure.axes[0]
    np.testing.assert_allclose(_lines(ax, "GS9-EKF")[0].get_ydata(), [2 / 3, 0])
    np.testing.assert_allclose(_lines(ax, "a coin toss")[0].get_ydata(), 0.5)
    assert ax.get_xlabel() == "time [s]" and "[-]" in ax.get_ylabel()
    plt.close(figure)


def test_sign_scatter_figure_draws_one_panel_per_estimator_and_time():
    t = np.array([0.0, 1.0, 2.0])
    truth = np.array([[0.1, 0.2, 0.3], [-0.1, -0.2, -0.3]])
    estimates = {"EKF": -truth, "UKF": truth}
    figure = plotting.sign_scatter_figure(t, truth, estimates, times=(0.9, 2.0))
    assert len(figure.axes) == 4
    first = figure.axes[0]
    np.testing.assert_allclose(_lines(first, "runs")[0].get_xdata(), truth[:, 1])  # t = 1 s
    np.testing.assert_allclose(_lines(first, "runs")[0].get_ydata(), -truth[:, 1])
    assert first.get_title() == "EKF, t = 1 s"
    assert figure.axes[3].get_title() == "UKF, t = 2 s"
    assert first.get_xlabel() == "$y$ [m]" and first.get_ylabel() == r"$\hat y$ [m]"
    mirror = _lines(first, r"$\hat y = -y$")[0]
    assert mirror.get_ydata()[0] == -mirror.get_xdata()[0]
    # One legend above the panels, off the data.
    assert all(ax.get_legend() is None for ax in figure.axes)
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert labels == [r"$\hat y = y$", r"$\hat y = -y$", "runs"]
    with pytest.raises(ValueError, match="truth"):
        plotting.sign_scatter_figure(t, truth[:, :2], estimates, times=(1.0,))
    plt.close(figure)


def test_estimators_without_a_book_colour_get_colours_no_other_estimator_has():
    ratios = np.ones((7, 6))
    labels = ["EKF", "UKF", "report EKF", "report UKF", "GS9-EKF"]
    figure = plotting.efficiency_figure(T, dict.fromkeys(labels, ratios), states=(0,))
    colors = [_lines(figure.axes[0], label)[0].get_color() for label in labels]
    assert colors[:2] == [plotting.COLORS["ekf"], plotting.COLORS["ukf"]]
    assert len(set(colors)) == len(colors)
    plt.close(figure)
