"""The real-vehicle figures draw what they are given, labelled, with units."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv.plotting import real_vehicle

BEACONS = {"range_0": (0.0, 10.0), "range_5": (10.0, 0.0)}


def test_map_shows_the_truth_the_paths_and_each_beacon_by_its_id():
    truth = np.c_[np.linspace(0, 5, 11), np.zeros(11)]
    figure = real_vehicle.plaza_map_figure(BEACONS, truth, {"dead reckoning": truth + 1.0})
    ax = figure.axes[0]
    labels = [line.get_label() for line in ax.lines]
    assert {"ground truth", "dead reckoning", "beacon"} <= set(labels)
    assert sorted(text.get_text() for text in ax.texts) == ["0", "5"]
    assert ax.get_xlabel() == "$x$ [m]" and ax.get_ylabel() == "$y$ [m]"
    assert ax.get_legend() is not None
    plt.close(figure)


def test_range_residuals_and_the_scale_s_line():
    distance = np.linspace(5, 50, 20)
    figure = real_vehicle.range_residual_figure(
        {"range_0": distance}, {"range_0": 1.07 * distance}, scale=1.07
    )
    ax = figure.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), 0.07 * distance)
    x, y = ax.lines[1].get_data()
    np.testing.assert_allclose(y, 0.07 * np.asarray(x))
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()
    plt.close(figure)


def test_the_surface_marks_its_maximum_and_the_bias_alone():
    scales = np.linspace(1.0, 1.1, 11)
    biases = np.linspace(-1.0, 3.0, 9)
    surface = -((scales[:, None] - 1.07) ** 2) * 1e5 - (biases[None] - 0.0) ** 2 * 10
    figure = real_vehicle.likelihood_surface_figure(scales, biases, surface)
    ax = figure.axes[0]
    star, circle = ax.lines
    assert star.get_xdata()[0] == 0.0 and star.get_ydata()[0] == pytest.approx(1.07)
    assert circle.get_ydata()[0] == 1.0
    assert "lower" in circle.get_label()
    plt.close(figure)


def test_pose_errors_with_their_bands():
    t = np.linspace(0, 10, 11)
    error = np.outer(np.sin(t), [1.0, 2.0, 0.1])
    cov = np.broadcast_to(np.diag([1.0, 4.0, 0.01]), (11, 3, 3))
    figure = real_vehicle.pose_error_figure(t, {"EKF": (error, cov)})
    for index, ax in enumerate(figure.axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), error[:, index])
        band = ax.collections[0].get_paths()[0].vertices[:, 1]
        assert band.max() == pytest.approx(3 * np.sqrt(np.diag(cov[0])[index]))
        assert "[" in ax.get_ylabel()
    plt.close(figure)


def test_the_comparison_s_ratios_are_to_the_reference():
    results = {"Plaza1": {"RTS": 0.3, "GTSAM": 0.2}, "Plaza2": {"RTS": 0.4, "GTSAM": 0.4}}
    figure = real_vehicle.smoother_comparison_figure(results, reference="GTSAM")
    ratios = np.concatenate([line.get_ydata() for line in figure.axes[1].lines[:2]])
    np.testing.assert_allclose(sorted(ratios), [1.0, 1.0, 1.0, 1.5])
    # The peer gets a colour of its own, not a role's.
    colors = {patch.get_facecolor() for patch in figure.axes[0].patches}
    assert len(colors) == 2
    plt.close(figure)
    with pytest.raises(ValueError, match="reference"):
        real_vehicle.smoother_comparison_figure(results, reference="UKF")
