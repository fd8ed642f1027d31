"""The figures of the chapter from Bayes to the Kalman filter: what they draw, where."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import conditioning, plotting


def legend_outside_the_axes(figure):
    """The figure's legend lies above every axes: it hides no data."""
    figure.canvas.draw()
    (legend,) = figure.legends
    box = legend.get_window_extent()
    return all(box.y0 >= ax.get_window_extent().y1 - 1 for ax in figure.axes)


def test_the_conditioning_figure_slices_the_joint_at_the_measured_value():
    joint = conditioning.linear_joint([0.02], [[0.0025]], [[1.0]], [[1e-4]])
    posterior = conditioning.condition(*joint, [1], [0.03])
    figure = plotting.conditioning_figure(
        *joint, 0.03, (posterior[0][0], posterior[1][0, 0]), (0.03, 1e-4)
    )
    joint_ax, density_ax = figure.axes
    # The measured value is a horizontal line at z, and the posterior's mean sits on it.
    (line,) = [ln for ln in joint_ax.get_lines() if ln.get_label() == "measured $z$"]
    np.testing.assert_allclose(line.get_ydata(), [0.03, 0.03])
    # The densities integrate to about one over the drawn range (the prior's +/- 4 sigma).
    for curve in density_ax.get_lines():
        x, y = curve.get_data()
        assert np.trapezoid(y, x) == pytest.approx(1.0, abs=0.01) or curve.get_label() == (
            "the sample alone"
        )
    assert density_ax.get_xlabel().endswith("[rad/s]") and "[s/rad]" in density_ax.get_ylabel()
    assert legend_outside_the_axes(figure)
    plt.close(figure)


def test_the_error_figure_draws_the_chosen_states_with_their_bands():
    t = np.linspace(0.0, 1.0, 11)
    truth = np.zeros((11, 6))
    mean = np.full((11, 6), 0.1)
    cov = np.broadcast_to(np.diag(np.arange(1.0, 7.0)) * 1e-2, (11, 6, 6))
    figure = plotting.linear_errors_figure(t, truth, {"Kalman filter": (mean, cov)}, states=(0, 5))
    assert len(figure.axes) == 2
    top, bottom = figure.axes
    np.testing.assert_allclose(top.get_lines()[0].get_ydata(), 0.1)
    # The band of the last state is +/- 2 sqrt(P_55).
    band = bottom.collections[0].get_paths()[0].vertices[:, 1]
    assert band.max() == pytest.approx(2 * np.sqrt(0.06))
    assert "[rad/s]" in bottom.get_ylabel() and bottom.get_xlabel() == "time [s]"
    assert legend_outside_the_axes(figure)
    plt.close(figure)


def test_the_spread_figure_draws_standard_deviations_on_a_log_scale():
    t = np.linspace(0.0, 1.0, 5)
    cov = np.broadcast_to(np.eye(6) * 4e-4, (5, 6, 6))
    figure = plotting.spread_figure(t, {"Kalman filter": cov, "RTS": cov / 4})
    top = figure.axes[0]
    assert top.get_yscale() == "log"
    np.testing.assert_allclose([ln.get_ydata()[0] for ln in top.get_lines()], [0.02, 0.01])
    assert top.get_ylabel().endswith("[m]")
    plt.close(figure)


def approximation_figure():
    """The approximation figure of two Gaussian joints (metres), exact posterior N(0, 1e-3)."""
    grid = np.linspace(-0.2, 0.2, 401)
    exact = conditioning.gaussian_density(grid, 0.0, 1e-3)
    joints = {"EKF": ([0.0, 0.0], np.eye(2) * 1e-3), "UKF": ([0.0, 0.01], np.eye(2) * 2e-3)}
    return plotting.approximation_figure(
        np.zeros((10, 2)), joints, 0.01, grid, exact,
        {"EKF": (0.0, 1e-3), "UKF": (0.01, 2e-3)}, truth=-0.04,
    )  # fmt: skip


def test_the_approximation_figure_shows_the_exact_posterior_and_each_gaussian():
    figure = approximation_figure()
    labels = [line.get_label() for line in figure.axes[1].get_lines()]
    assert labels == ["exact", "EKF's posterior", "UKF's posterior", "true $x$"]
    assert legend_outside_the_axes(figure)
    plt.close(figure)


def test_the_approximation_figure_draws_centimetres_and_labels_its_ellipses():
    figure = approximation_figure()
    joint_ax, density_ax = figure.axes
    # Drawn in cm, the densities (in 1/cm) still integrate to one.
    x, y = density_ax.get_lines()[0].get_data()
    assert x.max() == pytest.approx(20.0) and np.trapezoid(y, x) == pytest.approx(1.0, abs=1e-3)
    assert "[cm]" in density_ax.get_xlabel() and "[1/cm]" in density_ax.get_ylabel()
    # Each 2-sigma ellipse carries its label (no mean marker), 2 * sqrt(1e-3) m wide in cm.
    ellipses = {patch.get_label(): patch for patch in joint_ax.patches}
    assert set(ellipses) == {"EKF's Gaussian, 2$\\sigma$", "UKF's Gaussian, 2$\\sigma$"}
    assert ellipses["EKF's Gaussian, 2$\\sigma$"].width == pytest.approx(400 * np.sqrt(1e-3))
    (measured,) = [ln for ln in joint_ax.get_lines() if ln.get_label() == "measured $z$"]
    np.testing.assert_allclose(measured.get_ydata(), [1.0, 1.0])
    plt.close(figure)


def test_a_line_marker_at_the_ellipse_s_mean_is_drawn_in_its_colour():
    figure, ax = plt.subplots()
    plotting.plot_covariance_ellipse(ax, [0.0, 0.0], np.eye(2), color="C1", marker="+", label="a")
    plotting.plot_covariance_ellipse(ax, [1.0, 0.0], np.eye(2), color="C2", marker="o", label="b")
    plus, dot = ax.get_lines()
    assert plus.get_markeredgecolor() == "C1" and dot.get_markeredgecolor() == "white"
    plt.close(figure)
