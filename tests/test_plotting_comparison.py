"""The UKF and comparison figures draw what they are given; the tables hold one number a cell."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import plotting, statistics


def test_covariance_ellipse_has_the_axes_of_the_covariance():
    figure, axes = plotting.new_figure()
    cov = np.array([[4.0, 0.0], [0.0, 1.0]])
    ellipse = plotting.plot_covariance_ellipse(axes[0, 0], [1.0, 2.0], cov, sigmas=3.0)
    assert ellipse.center == (1.0, 2.0)
    assert {ellipse.width, ellipse.height} == {12.0, 6.0}  # 2 * 3 sigma along each axis
    # The long axis lies along x: a point 6 m right of the centre is on the ellipse.
    boundary = ellipse.get_patch_transform().transform([[1.0, 0.0]])[0]
    np.testing.assert_allclose(np.abs(boundary - [1.0, 2.0]).max(), 6.0)
    with pytest.raises(ValueError, match="positive definite"):
        plotting.plot_covariance_ellipse(axes[0, 0], [0, 0], -np.eye(2))
    plt.close(figure)


def test_transform_figure_draws_the_cloud_each_estimate_and_the_points():
    rng = np.random.default_rng(0)
    samples = rng.normal(size=(500, 6))
    points = np.zeros((13, 6))
    estimates = {"unscented": (np.zeros(6), np.eye(6)), "linearised": (np.ones(6), 2 * np.eye(6))}
    figure = plotting.transform_figure(samples, estimates, points=points)
    ax = figure.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_xdata(), samples[:, 0])
    assert len(ax.patches) == 2
    np.testing.assert_allclose(ax.patches[1].center, (1.0, 1.0))
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert any("13 sigma points" in label for label in labels)
    assert any(label.startswith("linearised") for label in labels)
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()
    plt.close(figure)


def test_angle_mean_figure_shows_the_jump_of_a_wrapped_estimate():
    t = np.linspace(0, 10, 101)
    truth = 0.5 * t  # passes pi at about 6.3 s
    wrapped = np.arctan2(np.sin(truth), np.cos(truth))
    figure = plotting.angle_mean_figure(t, truth, {"ours": truth, "atan2": wrapped})
    left, right = figure.axes
    differences = [
        line.get_ydata() for line in right.lines if line.get_label() in ("ours", "atan2")
    ]
    np.testing.assert_allclose(differences[0], 0.0)
    np.testing.assert_allclose(differences[1].min(), -2 * np.pi)  # the 2 pi step
    assert "not wrapped" in right.get_ylabel()
    assert left.get_xlabel() == "time [s]"
    plt.close(figure)


def test_rmse_figure_draws_the_rms_over_runs_of_each_state():
    t = np.linspace(0, 5, 11)
    error = np.ones((4, 11, 6)) * np.arange(1.0, 7.0)
    error[::2] *= -1  # the RMS does not see the sign
    figure = plotting.rmse_over_time_figure(t, {"EKF": error, "UKF": 2 * error})
    assert len(figure.axes) == 6
    for index, ax in enumerate(figure.axes):
        np.testing.assert_allclose(ax.lines[0].get_ydata(), index + 1.0)
        np.testing.assert_allclose(ax.lines[1].get_ydata(), 2 * (index + 1.0))
        assert ax.get_yscale() == "log"
        assert ax.get_ylabel().startswith("RMSE") and "[" in ax.get_ylabel()
    assert figure.axes[0].lines[1].get_color() == plotting.COLORS["ukf"]
    with pytest.raises(ValueError, match="shape"):
        plotting.rmse_over_time_figure(t, {"EKF": error[0]})
    plt.close(figure)


def test_rmse_panels_are_labelled_per_state_with_time_on_the_bottom_row():
    figure, axes = plt.subplots(3, 2)
    plotting.label_rmse_panels(axes, log=False)
    labels = [ax.get_ylabel() for ax in axes.ravel()]
    assert labels == ["RMSE " + label for label in plotting.STATE_LABELS]
    assert all(ax.get_yscale() == "linear" for ax in axes.ravel())
    assert [ax.get_xlabel() for ax in axes.ravel()] == ["", "", "", "", "time [s]", "time [s]"]
    plt.close(figure)


def test_paired_figure_counts_the_runs_in_which_the_second_is_better():
    first = np.array([1.0, 2.0, 3.0, 4.0])
    second = np.array([0.5, 2.5, 2.0, 3.0])
    figure = plotting.paired_figure(
        {"exact": (first, second), "tick": (second, first)}, labels=("EKF", "UKF"),
        quantity="RMSE of y [m]",
    )  # fmt: skip
    exact, tick = figure.axes
    np.testing.assert_allclose(exact.lines[0].get_xdata(), first)
    np.testing.assert_allclose(exact.lines[0].get_ydata(), second)
    assert exact.lines[0].get_label() == "UKF better in 3 of 4"
    assert tick.lines[0].get_label() == "UKF better in 1 of 4"
    assert exact.get_title() == "exact"
    assert "[m]" in exact.get_xlabel() and exact.get_ylabel().startswith("UKF")
    plt.close(figure)
    grid = plotting.paired_figure(
        {name: (first, second) for name in "abc"}, labels=("EKF", "UKF"), quantity="y [m]",
        ncols=2,
    )  # fmt: skip
    assert [ax.get_visible() for ax in grid.axes] == [True, True, True, False]
    plt.close(grid)


def test_markdown_table_has_one_number_per_cell():
    table = plotting.markdown_table(
        ["estimator", "timing", "x [mm]", "y [mm]"],
        {("EKF", "exact"): [1.234, np.nan], ("UKF", "tick"): [2.0, 3.0]},
        fmt=".1f",
    )
    lines = table.splitlines()
    assert lines[0] == "| estimator | timing | x [mm] | y [mm] |"
    assert lines[2] == "| EKF | exact | 1.2 | never |"
    assert lines[3] == "| UKF | tick | 2.0 | 3.0 |"
    with pytest.raises(ValueError, match="cells"):
        plotting.markdown_table(["a", "b"], {"row": [1.0, 2.0]})


def test_markdown_table_writes_its_numbers_with_a_function_when_given_one():
    table = plotting.markdown_table(["run", "x"], {"0": [0.5], "1": [np.nan]}, fmt="{:.0%}".format)
    assert table.splitlines()[2:] == ["| 0 | 50% |", "| 1 | never |"]


def test_paired_table_puts_each_comparison_in_its_column_in_the_tables_unit():
    # Differences known by hand: the mean -2 mm, the median -3 mm, b lower in one run of five.
    b = np.zeros(5)
    a = np.array([-0.003, -0.004, -0.003, 0.001, -0.001])
    one = statistics.paired_comparison(a, b)
    other = statistics.paired_comparison(-a, b)
    table = plotting.paired_table({"fixed": one, "prior": other}, ("UKF", "EKF"))
    rows = {line.split(" | ")[0].strip("| "): line.split(" | ")[1:] for line in table.splitlines()}
    assert table.splitlines()[0] == "| | fixed | prior |"
    assert rows["runs"] == ["5", "5 |"]
    assert rows["UKF lower in"] == ["4", "1 |"]
    assert rows["mean of UKF − EKF [mm]"] == ["−2.0", "2.0 |"]
    assert rows["median of UKF − EKF [mm]"] == ["−3.0", "3.0 |"]
    cell = rows["its 95 % interval (t) [mm]"][0].replace("−", "-")
    low, high = (float(v) for v in cell.strip("[]").split(","))
    assert low == pytest.approx(1e3 * one.mean_low, abs=0.05)
    assert high == pytest.approx(1e3 * one.mean_high, abs=0.05)
    with pytest.raises(ValueError, match="comparisons"):
        plotting.paired_table({}, ("UKF", "EKF"))
