"""The bad-data figures draw what they are given (not how it looks)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import plotting


def test_spoiled_samples_figure_marks_the_moved_and_the_missing_samples():
    from agv import faults
    from agv.measurements import Measurements

    times = np.round(np.arange(0, 1.0001, 0.05), 12)
    clean = Measurements.from_samples({"x": (times, times), "d_a": (times, 2 * times)})
    moved = faults.outliers(clean, np.random.default_rng(0), sensors=["x"], fraction=0.2)
    spoiled = faults.outage(moved, sensors=["d_a"], start=0.5, end=0.7)
    figure = plotting.spoiled_samples_figure(clean, spoiled)
    x_ax, range_ax = figure.axes
    kept, crosses, ticks = x_ax.lines
    assert len(crosses.get_xdata()) == 4 and len(kept.get_xdata()) == times.size - 4
    assert len(ticks.get_xdata()) == 0
    values = spoiled.of("x")[1]
    np.testing.assert_allclose(crosses.get_ydata(), values[values != times])
    np.testing.assert_allclose(range_ax.lines[2].get_xdata(), [0.5, 0.55, 0.6, 0.65])
    labels = [text.get_text() for text in range_ax.get_legend().get_texts()]
    assert labels == ["samples", "moved: 0", "missing: 4"]
    assert range_ax.get_ylabel() == plotting.SENSOR_LABELS["d_a"]
    with pytest.raises(ValueError, match="single run"):
        plotting.spoiled_samples_figure(
            Measurements.stack([clean, clean]), Measurements.stack([spoiled, spoiled])
        )
    plt.close(figure)


def test_rmse_ratio_figure_divides_the_rms_of_each_state_by_the_clean_one():
    t = np.linspace(0, 5, 11)
    clean = np.tile([1.0, 3.0], (11, 1)) * np.linspace(1, 2, 11)[:, None]
    pairs = {"gate off": (4 * clean, clean), "gate on": (clean, 2 * clean)}
    figure = plotting.rmse_ratio_figure(t, pairs, states=(0, 2), target=1.5)
    assert len(figure.axes) == 2
    for ax in figure.axes:
        ratios = [line.get_ydata() for line in ax.lines if line.get_label().startswith("gate")]
        np.testing.assert_allclose(ratios[0], 4.0)
        np.testing.assert_allclose(ratios[1], 0.5)
        assert ax.get_yscale() == "log" and ax.get_xlabel() == "time [s]"
    assert [ax.get_title() for ax in figure.axes] == [r"$x$", r"$\theta$"]
    (legend,) = figure.legends  # one legend above the panels, off the data
    labels = [text.get_text() for text in legend.get_texts()]
    assert labels == ["gate off", "gate on", "ratio 1.5"]
    with pytest.raises(ValueError, match="clean"):
        plotting.rmse_ratio_figure(t, {"a": (clean, clean[0])}, states=(0, 2))
    plt.close(figure)


def test_gate_lockout_figure_draws_errors_bands_and_the_count_of_rejections():
    t = np.linspace(0, 2, 21)
    error = np.tile(np.linspace(0, 1, 21)[:, None], (1, 6))
    cov = np.broadcast_to(np.eye(6) * 0.01, (21, 6, 6))
    figure = plotting.gate_lockout_figure(
        t, {"EKF": (error, cov, [0.5, 0.2, 1.0]), "GS-EKF": (error, cov, [])}, states=(1, 2)
    )
    axes = np.array(figure.axes).reshape(3, 2)
    np.testing.assert_allclose(axes[0, 0].lines[0].get_ydata(), error[:, 1])
    band = axes[1, 0].collections[0].get_paths()[0].vertices[:, 1]
    np.testing.assert_allclose([band.min(), band.max()], [-0.3, 0.3])
    counter = axes[2, 0].lines[0]
    np.testing.assert_allclose(counter.get_xdata(), [0.0, 0.2, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(counter.get_ydata(), [0, 1, 2, 3, 3])
    assert axes[0, 0].get_title() == "EKF: 3 rejected"
    assert axes[0, 1].get_title() == "GS-EKF: 0 rejected"
    assert "[m]" in axes[0, 0].get_ylabel() and "[rad]" in axes[1, 0].get_ylabel()
    assert axes[2, 1].get_xlabel() == "time [s]"
    plt.close(figure)


def test_outage_figure_draws_the_rmse_and_sigma_of_each_column_with_the_window():
    t = np.linspace(10, 20, 11)
    rmse = np.tile([1.0, 2.0], (11, 1))
    sigma = np.tile([3.0, np.sqrt(8.0)], (11, 1))
    figure = plotting.outage_figure(
        t, {"outage": (rmse, sigma)}, window=(12.0, 14.0), shown=(11.0, 19.0)
    )
    x_ax, y_ax = figure.axes
    drawn_rmse, drawn_sigma = (line.get_ydata() for line in y_ax.lines)
    np.testing.assert_allclose(drawn_rmse, 2.0)
    np.testing.assert_allclose(drawn_sigma, np.sqrt(8.0))
    np.testing.assert_allclose(x_ax.lines[1].get_ydata(), 3.0)  # x's own column
    shaded = y_ax.patches[0]
    assert (shaded.get_x(), shaded.get_x() + shaded.get_width()) == (12.0, 14.0)
    assert x_ax.get_xlim() == (11.0, 19.0)
    assert "[m]" in x_ax.get_ylabel() and "[m]" in y_ax.get_ylabel()
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert labels == ["outage", "outage: RMSE", r"outage: $\sigma$"]
    with pytest.raises(ValueError, match="sigma"):
        plotting.outage_figure(t, {"outage": (rmse, sigma[:, 0])}, window=(12.0, 14.0))
    plt.close(figure)


def test_recovery_figure_draws_each_filters_fraction_within_the_tolerance():
    t = np.linspace(0, 3, 4)
    within = {"EKF": [0.0, 0.25, 0.75, 0.75], "GS-EKF": [0.0, 0.0, 0.0, 0.5]}
    figure = plotting.recovery_figure(t, within, tolerance=0.02)
    (ax,) = figure.axes
    np.testing.assert_allclose(ax.lines[0].get_ydata(), within["EKF"])
    np.testing.assert_allclose(ax.lines[1].get_ydata(), within["GS-EKF"])
    assert "0.02 rad" in ax.get_ylabel() and "[-]" in ax.get_ylabel()
    assert [text.get_text() for text in figure.legends[0].get_texts()] == ["EKF", "GS-EKF"]
    with pytest.raises(ValueError, match="tolerance"):
        plotting.recovery_figure(t, within, tolerance=0.0)
    with pytest.raises(ValueError, match="fractions"):
        plotting.recovery_figure(t, {"EKF": [0.0, 2.0, 0.0, 0.0]}, tolerance=0.02)
    plt.close(figure)
