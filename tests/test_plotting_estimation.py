"""The estimator figures draw what they are given, with labelled axes."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from agv import plotting


def test_error_figure_draws_each_error_and_its_three_sigma_band():
    t = np.linspace(0, 10, 21)
    error = np.outer(np.sin(t), np.arange(1, 7))
    cov = np.broadcast_to(np.diag(np.arange(1.0, 7.0)), (21, 6, 6))
    figure = plotting.error_figure(t, {"EKF": (error, cov)})
    axes = figure.axes
    assert len(axes) == 6
    for index, ax in enumerate(axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), error[:, index])
        band = ax.collections[0].get_paths()[0].vertices[:, 1]
        np.testing.assert_allclose(band.max(), 3 * np.sqrt(index + 1))
        assert "[" in ax.get_ylabel()  # a unit
    assert axes[-1].get_xlabel() == "time [s]"
    plt.close(figure)


def test_error_figure_zooms_on_the_transient():
    t = np.linspace(0, 10, 101)
    error = np.where(t[:, None] < 2, 1.0, 100.0) * np.ones((101, 6))
    figure = plotting.error_figure(t, {"UKF": (error, None)}, until=1.5)
    assert figure.axes[0].get_xlim() == (0.0, 1.5)
    assert figure.axes[0].get_ylim()[1] < 2  # scaled to what is visible
    plt.close(figure)


def test_path_figure_shows_the_truth_and_each_estimate_whole_and_zoomed():
    t = np.linspace(0, 10, 101)
    truth = np.zeros((101, 6))
    truth[:, 0] = t
    estimate = truth + 0.1
    figure = plotting.path_figure(t, truth, {"RTS": estimate}, zoom_until=2.0)
    whole, zoom = figure.axes
    labels = [line.get_label() for line in whole.lines]
    assert "truth" in labels and "RTS" in labels
    assert np.max(zoom.lines[0].get_xdata()) <= 2.0
    assert np.max(whole.lines[0].get_xdata()) == 10.0
    plt.close(figure)
