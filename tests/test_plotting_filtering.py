"""The filter figures draw the timeline, the innovations and the RMSE they are given."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import agv
from agv import plotting
from agv.filters import build_timeline
from agv.filters.system import LinearSystem
from agv.scenario import InputProfile, Scenario, Sensor


def _scenario(edge: float = 0.12) -> Scenario:
    """A 0.3 s scenario on a 0.05 s grid: an encoder every 0.08 s, a lidar every 0.05 s,
    and a steering pulse from ``edge`` on."""
    return Scenario(
        name="timeline",
        description="a short scenario to draw",
        duration=0.3,
        inputs=InputProfile([0.0, edge], [[1.0, 0.0], [1.0, 0.5]]),
        input_noise_cov=np.diag([1e-2, 1e-2]),
        sensors=(Sensor("psi", 0.08, 1e-2), Sensor("x", 0.05, 1e-2)),
        x0=np.zeros(6),
        P0=np.eye(6),
    )


def _measurements(scenario: Scenario) -> agv.Measurements:
    times = {sensor.name: sensor.sample_times(scenario.duration) for sensor in scenario.sensors}
    return agv.Measurements.from_samples({name: (t, np.zeros(t.size)) for name, t in times.items()})


def _line(ax, label):
    (line,) = [line for line in ax.lines if line.get_label() == label]
    return line


def test_filter_input_edges_are_the_true_edges_in_exact_and_the_next_grid_time_in_tick():
    scenario = _scenario(edge=0.12)
    measurements = _measurements(scenario)
    exact = build_timeline(scenario, measurements, "exact").input_edges()
    tick = build_timeline(scenario, measurements, "tick").input_edges()
    np.testing.assert_allclose(exact, [0.12])
    np.testing.assert_allclose(tick, [0.15])


def test_timeline_draws_each_sample_where_its_timing_uses_it():
    scenario = _scenario()
    measurements = _measurements(scenario)
    figure = plotting.timeline_figure(scenario, measurements, until=0.3)
    exact, tick = figure.axes
    encoder_row = 3  # rows 4 to 1 from the top: phi_dot, psi, x, d_a; events at 0
    for ax, expected in ((exact, [0.0, 0.08, 0.16, 0.24]), (tick, [0.0, 0.1, 0.2, 0.25])):
        used = _line(ax, "sample, where used")
        on_row = used.get_ydata() == encoder_row
        np.testing.assert_allclose(np.sort(used.get_xdata()[on_row]), expected)
    # Only the tick timing uses samples late; the hollow markers sit at their own times.
    late = _line(tick, "sample's own time, if used later")
    np.testing.assert_allclose(np.sort(late.get_xdata()), [0.08, 0.16, 0.24])
    assert not [line for line in exact.lines if line.get_label().startswith("sample's own")]
    # Events: every grid time in both, and the sample times inside a step in exact only.
    np.testing.assert_allclose(_line(tick, r"grid time: fresh $w_k$").get_xdata(), scenario.grid)
    np.testing.assert_allclose(
        _line(exact, "sample time in a step").get_xdata(), [0.08, 0.16, 0.24]
    )
    labels = [label.get_text() for label in exact.get_yticklabels()]
    assert labels == [*plotting.TIMELINE_ROWS.values(), "filter events"]
    assert exact.get_xlim()[1] == pytest.approx(0.31)
    plt.close(figure)


def _linear_result(batch: bool = False):
    scenario = _scenario()
    system = LinearSystem(
        np.zeros((6, 6)), np.zeros((6, 2)), {"psi": np.eye(6)[3], "x": np.eye(6)[0]}
    )
    measurements = _measurements(scenario)
    values = np.linspace(0.0, 0.1, len(measurements))
    if batch:
        values = np.stack([values, values])
    measurements = agv.Measurements(measurements.times, measurements.sensors, values)
    x0 = np.zeros((2, 6)) if batch else np.zeros(6)
    return agv.ekf(measurements, scenario, x0, system=system)


def test_innovations_are_drawn_with_their_predicted_band():
    result = _linear_result()
    events = result.events
    j, slot = np.nonzero((events.sensors == "x") & events.used)
    figure = plotting.innovation_figure({"EKF": result}, "x")
    (ax,) = figure.axes
    assert ax.get_title() == "EKF"
    dots = _line(ax, "innovations")
    np.testing.assert_allclose(dots.get_xdata(), events.time[j])
    np.testing.assert_allclose(dots.get_ydata(), events.innovation[j, slot])
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    expected = 3 * np.sqrt(events.innovation_cov[j, slot, slot])
    np.testing.assert_allclose(band.max(), expected.max())
    assert ax.get_ylabel() == "innovation of $x$ [m]"
    plt.close(figure)


def test_innovations_refuse_a_batch_and_an_unknown_sensor():
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="single run"):
        plotting.plot_innovations(ax, _linear_result(batch=True), "x")
    with pytest.raises(ValueError, match="sensor"):
        plotting.plot_innovations(ax, _linear_result(), "sonar")
    plt.close(ax.figure)


def test_rmse_figure_marks_the_mean_and_spans_the_range_of_each_setting():
    whole = {"a": np.array([[1.0] * 6, [3.0] * 6]), "b": np.array([[10.0] * 6, [30.0] * 6])}
    late = {"a": whole["a"] / 10, "b": whole["b"] / 10}
    figure = plotting.settings_rmse_figure(whole, late=late)
    assert len(figure.axes) == 6
    for state, ax in enumerate(figure.axes):
        means = _line(ax, "over the run")
        np.testing.assert_allclose(means.get_xdata(), [2.0, 20.0])
        np.testing.assert_allclose(_line(ax, "after 10 s").get_xdata(), [0.2, 2.0])
        spans = ax.collections[0].get_segments()
        np.testing.assert_allclose([s[:, 0] for s in spans], [[1.0, 3.0], [10.0, 30.0]])
        assert ax.get_xscale() == "log"
        assert ax.get_xlabel() == f"RMSE of {plotting.STATE_LABELS[state]}"
    assert [label.get_text() for label in figure.axes[0].get_yticklabels()] == ["a", "b"]
    plt.close(figure)


def test_rmse_figure_needs_the_same_settings_late():
    with pytest.raises(ValueError, match="same settings"):
        plotting.settings_rmse_figure({"a": np.ones((2, 6))}, late={"b": np.ones((2, 6))})
