"""Tests of the model chapters' whole figures: what they draw, where, and how labelled."""

from dataclasses import replace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import motion, plotting, variations
from agv.params import VehicleParams
from agv.scenario import case_study, validation_cases
from agv.simulation import simulate


@pytest.fixture(scope="module")
def run():
    return simulate(replace(case_study(), duration=3.0), 1)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _texts(fig):
    return [text.get_text() for ax in fig.axes for text in ax.texts]


def _legend_labels(ax_or_fig):
    legend = ax_or_fig.get_legend() if hasattr(ax_or_fig, "get_legend") else None
    legends = [legend] if legend is not None else list(getattr(ax_or_fig, "legends", []))
    return [text.get_text() for item in legends for text in item.get_texts()]


@pytest.mark.parametrize("chassis_position", ["report", "own-centre"])
def test_diagram_marks_the_points_upright_at_their_places(chassis_position):
    params = VehicleParams(chassis_position=chassis_position)
    state = np.array([1.0, 0.5, 0.35, 0.5, 0.0, 0.0])
    fig, axes = plotting.new_figure()
    ax = plotting.draw_vehicle_diagram(axes[0, 0], params, state)
    for name in ("O", "G", "P", "F_1", "F_2"):
        assert rf"$\mathrm{{{name}}}$" in _texts(fig)
    along = np.array([np.cos(0.35), np.sin(0.35)])
    dots = [line.get_xydata()[0] for line in ax.get_lines() if line.get_marker() == "o"]
    for distance in (0.0, params.lG, params.L):
        assert min(np.linalg.norm(dot - (state[:2] - distance * along)) for dot in dots) < 1e-12


def test_diagram_dimensions_have_extension_lines_from_their_points():
    params = VehicleParams()
    state = np.array([1.0, 0.5, 0.35, 0.5, 0.0, 0.0])
    fig, axes = plotting.new_figure()
    ax = plotting.draw_vehicle_diagram(axes[0, 0], params, state)
    along = np.array([np.cos(0.35), np.sin(0.35)])
    right = np.array([np.sin(0.35), -np.cos(0.35)])
    lines = [line.get_xydata() for line in ax.get_lines() if len(line.get_xydata()) == 2]
    # O and P for L, O and G for l_G: a line from next to each point, perpendicular to the
    # body axis, out past the chassis's right side to the dimension line.
    for distance in (0.0, params.lG, params.L):
        point = state[:2] - distance * along
        assert any(
            np.linalg.norm(start - point) < 0.1
            and abs(np.dot(end - start, along)) < 1e-12
            and np.dot(end - point, right) > params.d + 0.1
            for start, end in lines
        ), distance
    assert {r"$L$", r"$l_G$", r"$d$"} <= set(_texts(fig))


def test_time_labels_sit_outside_the_chassis_on_the_side_away_from_the_path():
    params = VehicleParams()
    t = np.linspace(0.0, 2.0, 21)
    states = np.zeros((21, 6))
    states[:, 0] = 3.0 * t  # heading +x, the path bends to the left (+y), so the path
    states[:, 1] = 0.8 * t**2  # behind the vehicle at t = 1 s lies on its right side
    _, ax = plt.subplots()
    plotting.mark_instants(ax, t, states, [1.0], params=params)
    (label,) = [text for text in ax.texts if text.get_text() == "1 s"]
    # Beside the middle of the chassis's left side, a few points further out.
    np.testing.assert_allclose(label.xy, [3.0 + params.f - params.Lv / 2, 0.8 + params.d])
    assert label.get_va() == "bottom"
    # Told the side, it obeys.
    _, ax = plt.subplots()
    plotting.mark_instants(ax, t, states, [1.0], params=params, label_side=-1)
    assert ax.texts[-1].xy[1] == pytest.approx(0.8 - params.d)


def test_energy_balance_figure_draws_work_as_markers_over_the_energy():
    t = np.linspace(0.0, 3.0, 61)
    balances = {
        "derived": motion.EnergyBalance(t, t**2, t**2),
        "report": motion.EnergyBalance(t, t**2, 0.9 * t**2),
    }
    fig = plotting.energy_balance_figure(balances, marker_every=1.0)
    top, bottom = fig.axes
    markers = [line for line in top.get_lines() if line.get_linestyle() == "None"]
    assert len(markers) == 2 and all(len(line.get_xdata()) == 4 for line in markers)
    np.testing.assert_allclose(markers[1].get_ydata(), 0.9 * np.arange(4.0) ** 2 / 1e3)
    assert bottom.get_yscale() == "log"
    derived_line = bottom.get_lines()[0]
    assert np.all(derived_line.get_ydata() == 1e-17)  # a perfect balance sits on the floor
    assert "[kJ]" in top.get_ylabel() and "E_\\tau" in bottom.get_ylabel()
    assert _legend_labels(bottom) == list(plotting.VARIANT_LABELS.values())


def test_variant_states_figure_marks_the_time_on_every_panel(run):
    report = run.x + 1.0  # another path, so that a swapped label would show
    fig = plotting.variant_states_figure(run.t, {"derived": run.x, "report": report}, marker=1.5)
    assert len(fig.axes) == 6
    for index, ax in enumerate(fig.axes):
        assert any(np.all(np.asarray(line.get_xdata()) == 1.5) for line in ax.get_lines())
        drawn = {line.get_label(): line.get_ydata() for line in ax.get_lines()}
        np.testing.assert_array_equal(drawn[plotting.VARIANT_LABELS["derived"]], run.x[:, index])
        np.testing.assert_array_equal(drawn[plotting.VARIANT_LABELS["report"]], report[:, index])
    assert _legend_labels(fig.axes[0]) == list(plotting.VARIANT_LABELS.values())


def test_mechanism_figure_draws_the_first_cases_wheel_rate(run):
    fig = plotting.mechanism_figure({"one": run}, reversal=1.0)
    rate_ax = fig.axes[2]
    dashed = [line for line in rate_ax.get_lines() if line.get_linestyle() == "--"]
    np.testing.assert_allclose(dashed[0].get_ydata(), motion.wheel_yaw_rate(run))
    with pytest.raises(ValueError, match="cases"):
        plotting.mechanism_figure({"a": run, "b": run, "c": run}, reversal=1.0)


def test_case_inputs_figure_zooms_on_the_pulse_edges(run):
    fig = plotting.case_inputs_figure(run, window=0.15)
    bottom = fig.axes[2:]
    assert [ax.get_xlim() for ax in bottom] == [
        pytest.approx((0.43, 0.73)),
        pytest.approx((1.69, 1.99)),
    ]
    assert [ax.get_title() for ax in bottom] == [
        "steering torque near 0.58 s",
        "steering torque near 1.84 s",
    ]
    assert all(ax.get_ylabel() == plotting.INPUT_LABELS[1] for ax in bottom)
    no_pulse = simulate(replace(validation_cases()[0], duration=1.0), 0)
    with pytest.raises(ValueError, match="edges"):
        plotting.case_inputs_figure(no_pulse)


def test_case_path_figure_marks_the_target_and_cuts_the_early_panel(run):
    report = simulate(replace(case_study(), duration=3.0), 1, variant="report")
    runs = {"derived": run, "report": report}
    fig = plotting.case_path_figure(runs, target=(6.75, 4.81), early=1.0, instants=((2,), (0,)))
    whole, first = fig.axes
    stars = [line for line in whole.get_lines() if line.get_marker() == "*"]
    np.testing.assert_allclose(stars[0].get_xydata(), [[6.75, 4.81]])
    early = run.t <= 1.0
    for ax, shown in ((whole, slice(None)), (first, early)):
        paths = {line.get_label(): line.get_xydata() for line in ax.get_lines()}
        for variant, drawn in runs.items():
            np.testing.assert_array_equal(paths[plotting.VARIANT_LABELS[variant]],
                                          drawn.x[shown, :2])  # fmt: skip
    assert np.abs(report.x[:, :2] - run.x[:, :2]).max() > 1e-3  # the two paths differ
    assert "the report's end point" in _legend_labels(fig)


def test_sensors_figure_has_a_row_per_sensor_and_zooms_on_the_truth(run):
    fig = plotting.sensors_figure(run, zoom=(1.0, 2.0))
    assert len(fig.axes) == 2 * len(run.scenario.sensors)
    labels = [ax.get_ylabel() for ax in fig.axes[::2]]
    assert labels == [plotting.SENSOR_LABELS[s.name] for s in run.scenario.sensors]
    assert plotting.SENSOR_LABELS["d_a"] == r"$\rho$ [m]"
    zoom = fig.axes[1]
    times, exact = run.true_measurements.of(run.scenario.sensors[0].name)
    inside = (times >= 1.0) & (times <= 2.0)
    truth_line = next(line for line in zoom.get_lines() if line.get_label() == "truth")
    np.testing.assert_array_equal(truth_line.get_ydata(), exact[inside])
    assert zoom.get_xlim() == (1.0, 2.0)


def test_reversal_and_sweep_figures_draw_their_references(run):
    fig = plotting.reversal_figure(run, reversal=1.2)
    for ax in fig.axes:
        assert any(np.all(np.asarray(line.get_xdata()) == 1.2) for line in ax.get_lines())
    sweep = variations.SteeringSweep(
        factors=np.array([0.9, 1.1]),
        t=run.t,
        states=np.stack([run.x, run.x + 1.0]),
        reference_states=run.x,
    )
    noisy = run.x[-1, :2] + np.array([[0.3, 0.4], [0.6, 0.8]])  # 0.5 m and 1 m away
    fig = plotting.sweep_figure(sweep, noisy_ends=noisy, held_end=run.x[-1, :2], held_shift=0.2)
    distance_ax = fig.axes[1]
    levels = sorted(line.get_ydata()[0] for line in distance_ax.get_lines()[1:])
    np.testing.assert_allclose(levels, [0.2, 0.75])


def test_local_errors_figure_draws_spread_errors_and_the_cut_steps(run):
    errors = [motion.local_errors(run, method) for method in ("euler", "rk4")]
    spread = motion.noise_spread(run)
    fig = plotting.local_errors_figure(errors, spread)
    panels = [ax for ax in fig.axes if ax.get_ylabel()]
    assert len(panels) == 6
    for index, ax in enumerate(panels):
        assert ax.get_yscale() == "log"
        assert "error" in ax.get_ylabel()
        spread_line, _, rk4_line, cut = ax.get_lines()
        np.testing.assert_allclose(spread_line.get_ydata(), np.maximum(spread[:, index], 1e-16))
        np.testing.assert_allclose(
            rk4_line.get_ydata(), np.maximum(np.abs(errors[1].pieces[:, index]), 1e-16)
        )
        np.testing.assert_array_equal(cut.get_xdata(), [0.55, 1.8])
