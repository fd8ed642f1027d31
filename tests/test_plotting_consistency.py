"""The Monte Carlo figures draw the result's RMSE, NEES, NIS and normalised errors, with
their bands; the table holds one configuration a row."""

from dataclasses import replace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from scipy.stats import chi2

from agv import plotting, statistics
from agv.montecarlo import MonteCarlo
from agv.scenario import case_study

RUNS, STEPS, UPDATES = 40, 11, 5


def _result():
    """A made-up result: 'ekf' with errors of exactly one standard deviation and 'report'
    with ten; every update has two samples, at 0.1 s, 0.2 s, ..."""
    scenario = replace(case_study(), duration=0.5)
    t = scenario.grid
    assert t.size == STEPS
    signs = np.where(np.arange(RUNS) % 2, 1.0, -1.0)[:, None, None]
    sigma = np.arange(1.0, 7.0) * 1e-2
    unit = signs * np.broadcast_to(sigma, (RUNS, STEPS, 6))
    errors = {"ekf": unit, "report": 10 * unit, "rts": unit}
    variances = {name: np.broadcast_to(sigma**2, (RUNS, STEPS, 6)) for name in errors}
    nees = {name: np.sum(e**2 / variances[name], axis=-1) for name, e in errors.items()}
    dof = np.full((RUNS, UPDATES), 2)
    nis = {"ekf": np.full((RUNS, UPDATES), 2.0), "report": np.full((RUNS, UPDATES), 20.0)}
    time = 0.1 * np.arange(1, UPDATES + 1)
    return MonteCarlo(
        scenario=scenario, seed=0, start="fixed", t=t, truth=np.zeros((RUNS, STEPS, 6)),
        names=tuple(errors), errors=errors, variances=variances, nees=nees,
        nis={**nis, "rts": None}, dof={"ekf": dof, "report": dof, "rts": None},
        event_time={"ekf": time, "report": time, "rts": None},
        seconds={"ekf": 0.011, "report": 0.005, "rts": 0.015}, truth_seconds=0.006,
    )  # fmt: skip


@pytest.fixture(scope="module")
def result():
    return _result()


def test_rmse_figure_draws_each_rmse_with_its_band(result):
    figure = plotting.monte_carlo_rmse_figure(
        {"EKF": (result, "ekf"), "report's": (result, "report")}
    )
    assert len(figure.axes) == 6
    for index, ax in enumerate(figure.axes):
        ekf, report = ax.lines
        np.testing.assert_allclose(ekf.get_ydata(), (index + 1) * 1e-2)
        np.testing.assert_allclose(report.get_ydata(), (index + 1) * 1e-1)
        band = ax.collections[0].get_paths()[0].vertices[:, 1]
        low, high = np.sqrt(RUNS / chi2.ppf([0.975, 0.025], RUNS)) * (index + 1) * 1e-2
        np.testing.assert_allclose([band.min(), band.max()], [low, high])
        assert ax.get_ylabel().startswith("RMSE") and "[" in ax.get_ylabel()
    assert figure.axes[0].lines[0].get_color() == plotting.COLORS["ekf"]
    assert figure.axes[-1].get_xlabel() == "time [s]"
    plt.close(figure)


def test_consistency_figure_draws_the_nees_and_the_nis_per_sample_in_their_bands(result):
    figure = plotting.consistency_figure({"EKF": (result, "ekf"), "report's": (result, "report")})
    nees_ax, nis_ax = figure.axes
    np.testing.assert_allclose(nees_ax.lines[0].get_ydata(), 6.0)
    np.testing.assert_allclose(nees_ax.lines[1].get_ydata(), 600.0)
    lower, upper = chi2.ppf([0.025, 0.975], 6 * RUNS) / RUNS
    band = nees_ax.patches[0].get_path().vertices @ np.eye(2)
    corners = nees_ax.patches[0].get_patch_transform().transform(band)
    np.testing.assert_allclose(sorted(set(np.round(corners[:, 1], 9))), [lower, upper])
    # NIS divided by the two samples of each update: 1 for the EKF, 10 for the other.
    np.testing.assert_allclose(nis_ax.lines[0].get_ydata(), 1.0)
    np.testing.assert_allclose(nis_ax.lines[1].get_ydata(), 10.0)
    np.testing.assert_allclose(nis_ax.lines[0].get_xdata(), result.event_time["ekf"])
    nis_band = nis_ax.collections[0].get_paths()[0].vertices[:, 1]
    expected = chi2.ppf([0.025, 0.975], 2 * RUNS) / RUNS / 2
    np.testing.assert_allclose([nis_band.min(), nis_band.max()], expected)
    # One legend for both panels, above them, off the data.
    assert nees_ax.get_legend() is None and nis_ax.get_legend() is None
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert labels == [f"95 % band, {RUNS} runs", "EKF", "report's"]
    assert nis_ax.get_xlabel() == "time [s]" and nis_ax.get_ylabel()
    plt.close(figure)


def test_consistency_figure_of_a_smoother_has_no_nis(result):
    figure = plotting.consistency_figure({"RTS": (result, "rts")}, nis=False, until=0.3)
    assert len(figure.axes) == 1
    assert figure.axes[0].get_xlim() == (0.0, 0.3)
    plt.close(figure)
    with pytest.raises(ValueError, match="smoother"):
        plotting.consistency_figure({"RTS": (result, "rts")})
    with pytest.raises(ValueError, match="not in the result"):
        plotting.consistency_figure({"UKF": (result, "ukf")})
    fewer = replace(result, truth=result.truth[:10])
    with pytest.raises(ValueError, match="one number of runs"):
        plotting.consistency_figure({"EKF": (result, "ekf"), "fewer": (fewer, "ekf")})


def test_normalised_errors_figure_draws_each_state_in_each_configuration(result):
    figure = plotting.normalised_errors_figure(
        {"EKF": (result, "ekf"), "report's": (result, "report")}
    )
    ekf, report = figure.axes
    assert len(ekf.lines) == 6
    for line in ekf.lines:
        np.testing.assert_allclose(line.get_ydata(), 1.0)
    for line in report.lines:
        np.testing.assert_allclose(line.get_ydata(), 100.0)
    assert (ekf.get_title(), report.get_title()) == ("EKF", "report's")
    legend = [text.get_text() for text in report.get_legend().get_texts()]
    assert legend[1:] == [label.split(" [")[0] for label in plotting.STATE_LABELS]
    assert ekf.get_yscale() == "log" and ekf.get_xlabel() == "time [s]"
    plt.close(figure)


def test_components_figure_draws_the_measures_against_the_components():
    components = [1, 3, 9]
    figure = plotting.components_figure(
        components, {"NEES after 5 s": [0.5, 0.8, 0.9]}, {"y": [1.0, 0.7, 0.6]},
        targets={"NEES after 5 s": 0.9},
    )  # fmt: skip
    left, right = figure.axes
    np.testing.assert_allclose(left.lines[0].get_xdata(), components)
    np.testing.assert_allclose(left.lines[0].get_ydata(), [0.5, 0.8, 0.9])
    np.testing.assert_allclose(left.lines[1].get_ydata(), 0.9)  # the target
    np.testing.assert_allclose(right.lines[0].get_ydata(), [1.0, 0.7, 0.6])
    assert list(left.get_xticks()) == components
    assert left.get_xlabel() == "components $n_c$"
    plt.close(figure)
    with pytest.raises(ValueError, match="one value per n_c"):
        plotting.components_figure(components, {"a": [0.5]}, {})


def test_mixture_weights_figure_counts_the_components_that_carry_weight():
    time = np.array([0.0, 1.0, 2.0])
    weights = np.zeros((4, 3, 3))
    weights[:, :, 0] = 1 / 3  # all three count
    weights[:, :2, 1] = 0.5  # two do
    weights[:, 0, 2] = 1.0  # one does
    figure = plotting.mixture_weights_figure(time, weights)
    ax = figure.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [3.0, 2.0, 1.0])
    np.testing.assert_allclose(ax.lines[1].get_ydata(), 3.0)  # K
    assert ax.get_xlabel() == "time [s]" and "4 runs" in ax.get_legend().get_texts()[0].get_text()
    plt.close(figure)
    with pytest.raises(ValueError, match="shape"):
        plotting.mixture_weights_figure(time, weights[0])


def test_late_rmse_table_has_one_row_per_configuration(result):
    entries = {"report's": (result, "report"), "RTS": (result, "rts")}
    header, rule, report, _ = plotting.late_rmse_table(entries, late=0.2).splitlines()
    assert header.split(" | ")[1] == "$x$ [mm]" and len(header.split(" | ")) == 7
    cells = [cell.strip() for cell in report.strip("|").split("|")]
    assert cells[:2] == ["report's", "100"]  # 10 sigma of 10 mm, in mm
    assert len(rule.split("|")) == len(header.split("|"))


def test_consistency_table_has_one_row_per_configuration(result):
    entries = {"report's": (result, "report"), "RTS": (result, "rts")}
    header, rule, report, rts = plotting.consistency_table(entries, after=0.2).splitlines()
    cells = [cell.strip() for cell in report.strip("|").split("|")]
    # errors of ten standard deviations: NEES/n 100, NIS per sample 10, in every run alike
    assert cells == ["report's", str(RUNS), "100 (100–100)", "10.0 (10.0–10.0)", "5.0"]
    assert rts.strip("| ").split(" | ")[-2] == "-"  # a smoother has no NIS
    assert len(rule.split("|")) == len(header.split("|"))
    assert "after 0.2 s" in header.split(" | ")[2]


def _spread_result(result):
    """``result`` with the 'ekf' errors scaled run by run (factors 0.5 to 1.5), so that the
    runs' normalised errors differ and their mean has an interval of some width."""
    factors = np.linspace(0.5, 1.5, RUNS)[:, None, None]
    errors = {**result.errors, "ekf": factors * result.errors["ekf"]}
    nees = {**result.nees, "ekf": factors[:, :, 0] ** 2 * result.nees["ekf"]}
    return replace(result, errors=errors, nees=nees)


def test_run_means_are_one_for_errors_of_one_standard_deviation(result):
    np.testing.assert_allclose(result.run_nees("ekf"), 1.0)
    np.testing.assert_allclose(result.run_nees("report", after=0.2), 100.0)
    np.testing.assert_allclose(result.run_nis("ekf", after=0.25), 1.0)  # 2 / 2 samples
    np.testing.assert_allclose(result.run_nis("report", before=0.25), 10.0)
    np.testing.assert_allclose(result.run_nees("ekf", after=0.1, before=0.3), 1.0)
    with pytest.raises(ValueError, match="no samples"):
        result.run_nis("ekf", after=0.55)
    growing = replace(
        result, nees={**result.nees, "ekf": np.broadcast_to(6.0 * result.t, (RUNS, STEPS))}
    )
    np.testing.assert_allclose(
        growing.run_nees("ekf", after=0.175, before=0.375), 0.275
    )  # 0.2 to 0.35 s
    nis = {**result.nis, "ekf": np.broadcast_to(np.arange(1.0, 6.0), (RUNS, UPDATES))}
    growing = replace(result, nis=nis)  # 1, 2, ..., 5 over 2 samples each, at 0.1 s, 0.2 s, ...
    np.testing.assert_allclose(growing.run_nis("ekf", after=0.15, before=0.45), 9 / 6)
    np.testing.assert_allclose(result.run_normalised_errors("report"), 100.0)
    with pytest.raises(ValueError, match="smoother"):
        result.run_nis("rts")


def test_normalised_errors_table_gives_each_state_with_its_interval(result):
    spread = _spread_result(result)
    entries = {"EKF": (spread, "ekf"), "report's": (result, "report")}
    table = plotting.normalised_errors_table(entries, after=0.2)
    header, _, ekf, report = table.splitlines()
    assert header.split(" | ")[1] == "$x$" and len(header.split(" | ")) == 7
    assert report.strip("| ").split(" | ")[1:] == ["100 (100–100)"] * 6
    squares = np.linspace(0.5, 1.5, RUNS) ** 2  # each run's e^2/P, the same on every state
    interval = statistics.bootstrap_mean(squares)
    low, high = float(interval.low), float(interval.high)
    assert low < squares.mean() < high
    expected = plotting.interval_text(interval)
    assert ekf.strip("| ").split(" | ")[1:] == [expected] * 6
    with pytest.raises(ValueError, match="no grid time"):
        plotting.normalised_errors_table(entries, after=1.0)


def test_criteria_table_meets_a_consistent_filter_and_misses_an_over_confident_one(result):
    spread = _spread_result(result)  # 'ekf': e^2/P from 0.25 to 2.25 over the runs, mean 1.09
    entries = {"EKF": (result, "ekf"), "spread": (spread, "ekf"), "report's": (result, "report")}
    table = plotting.criteria_table(
        entries, nees=(0.9, 1.1), states=(0.8, 1.25), nis=(0.9, 1.1), after=0.2,
        windows_from=0.0, width=0.2,
    )  # fmt: skip
    rows = [line.strip("| ").split(" | ") for line in table.splitlines()[2:]]
    assert [row[-1] for row in rows[:3]] == ["met"] * 3  # errors of exactly one sigma
    assert rows[3][-1] == rows[4][-1] == "missed"  # the spread's intervals reach past 1.1
    assert rows[3][3] == plotting.interval_text(
        statistics.bootstrap_mean(spread.run_nees("ekf", 0.2))
    )
    assert rows[4][3].startswith("12 of 12 outside; farthest from 1: $x$, 0 to 0.2 s, 1.09")
    assert rows[5][-1] == "met"  # its NIS is untouched
    assert [row[-1] for row in rows[6:]] == ["missed"] * 3
    assert rows[6][1] == "NEES/$n$ after 0.2 s" and rows[6][2] == "0.9 to 1.1"


def test_farthest_is_the_largest_ratio_either_way():
    interval = statistics.Interval(
        value=np.array([[1.1, 0.5], [3.0, 0.2]]), low=np.zeros((2, 2)), high=np.ones((2, 2)),
        probability=0.95, runs=3,
    )  # fmt: skip
    assert plotting.farthest(interval) == (1, 1)  # 1 / 0.2 = 5 is farther than 3


def test_interval_text_writes_three_significant_digits():
    interval = statistics.Interval(
        value=np.array([1.0432, 2044.0]), low=np.array([0.98123, 1900.2]),
        high=np.array([1.1, 2210.0]), probability=0.95, runs=10,
    )  # fmt: skip
    assert plotting.interval_text(interval, 0) == "1.04 (0.981–1.10)"
    assert plotting.interval_text(interval, 1) == "2,040 (1,900–2,210)"


def test_window_consistency_figure_draws_each_window_with_its_interval(result):
    spread = _spread_result(result)
    entries = {"EKF": (spread, "ekf"), "report's": (result, "report")}
    figure = plotting.window_consistency_figure(entries, width=0.2, target=(0.8, 1.25))
    assert len(figure.axes) == 6
    squares = np.linspace(0.5, 1.5, RUNS) ** 2
    interval = statistics.bootstrap_mean(squares)
    for ax in figure.axes:
        ekf, report = (c for c in ax.containers)
        np.testing.assert_allclose(ekf.lines[0].get_ydata(), squares.mean())
        np.testing.assert_allclose(report.lines[0].get_ydata(), 100.0)
        assert ekf.lines[0].get_xdata().size == 2  # two whole windows of 0.2 s in 0.5 s
        segments = ekf.lines[2][0].get_segments()
        np.testing.assert_allclose(segments[0][:, 1], [interval.low, interval.high])
        assert ax.get_yscale() == "log" and "$e^2/P$" in ax.get_ylabel()
    assert figure.axes[-1].get_xlabel().startswith("time [s]")
    texts = [text.get_text() for text in figure.legends[0].get_texts()]
    assert {"EKF", "report's", "consistent: 1", "accepted, 0.8 to 1.25"} <= set(texts)
    plt.close(figure)


def test_table_numbers_have_two_significant_digits_and_thousands_separators():
    significant = plotting.consistency._significant
    assert [significant(v) for v in (0.0, 0.0067, 0.46, 6.14, 240.4, 13042.0, 298765.0)] == [
        "0",
        "0.0067",
        "0.46",
        "6.1",
        "240",
        "13,000",
        "300,000",
    ]
