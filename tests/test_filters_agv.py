"""The estimators on the AGV's case study: covariances, smoothing, timelines, bad input."""

import numpy as np
import pytest

import agv
from agv import filters
from agv.filters.gaussian import wrap
from agv.measurements import Measurements

CONFIGURATIONS = [
    (estimator, method, timing)
    for estimator in ("ekf", "ukf")
    for method in ("rk4", "euler")
    for timing in ("exact", "tick")
]


@pytest.fixture(scope="module")
def scenario():
    return agv.case_study()


@pytest.fixture(scope="module")
def run(simulated):
    return simulated.case_study(3)


@pytest.fixture(scope="module")
def batch(scenario):
    """Seeds 0 to 19, integrated together (each within 1e-6 m of its single run)."""
    batch = agv.simulate_batch(scenario, range(20), progress=False)
    return [batch.run(i) for i in range(20)], batch.measurements, batch.x0_estimate


def errors(estimate, truth):
    error = estimate - truth
    error[..., 2:4] = wrap(error[..., 2:4])
    return error


@pytest.mark.parametrize(("estimator", "method", "timing"), CONFIGURATIONS)
def test_every_covariance_stays_symmetric_positive_definite(
    scenario, run, estimator, method, timing
):
    result = getattr(filters, estimator)(
        run.measurements, scenario, run.x0_estimate, method=method, timing=timing, **filters.PLAIN
    )
    smoothed = (filters.rts if estimator == "ekf" else filters.urts)(result)
    for cov in (result.events.predicted_cov, result.events.filtered_cov, smoothed.event_cov):
        np.testing.assert_array_equal(cov, np.swapaxes(cov, -1, -2))
        assert np.all(np.linalg.eigvalsh(cov)[..., 0] > 0)
    assert np.all(np.isfinite(result.x)) and np.all(np.isfinite(smoothed.x))


def test_the_result_is_on_the_runs_grid(scenario, run):
    result = filters.ekf(run.measurements, scenario, run.x0_estimate, **filters.PLAIN)
    np.testing.assert_array_equal(result.t, run.t)
    assert result.x.shape == run.x.shape and result.P.shape == (*run.x.shape, 6)
    # The estimate at a grid time is the filtered moment of that time's event.
    events = result.events
    np.testing.assert_array_equal(events.time[result.grid_events], run.t)
    np.testing.assert_array_equal(result.x, events.filtered_mean[result.grid_events, :6])


def test_exact_timing_has_an_event_per_distinct_sample_time(scenario, run):
    exact = filters.ekf(run.measurements, scenario, run.x0_estimate, **filters.PLAIN)
    tick = filters.ekf(run.measurements, scenario, run.x0_estimate, timing="tick", **filters.PLAIN)
    assert exact.events.time.size == np.union1d(run.t, run.measurements.times).size
    np.testing.assert_array_equal(tick.events.time, run.t)
    # Every sample is used once in both.
    assert exact.events.dof.sum() + exact.events.rejected.sum() == len(run.measurements)
    assert tick.events.dof.sum() + tick.events.rejected.sum() == len(run.measurements)


@pytest.mark.parametrize(
    ("estimator", "smoother"), [("ekf", "rts"), ("ukf", "urts")], ids=["rts", "urts"]
)
def test_over_twenty_seeds_smoothing_lowers_the_error(scenario, batch, estimator, smoother):
    runs, measurements, starts = batch
    result = getattr(filters, estimator)(measurements, scenario, starts, **filters.PLAIN)
    smoothed = getattr(filters, smoother)(result)
    truth = np.stack([r.x for r in runs])
    filtered_rmse = np.sqrt(np.mean(errors(result.x, truth) ** 2, axis=(0, 1)))
    smoothed_rmse = np.sqrt(np.mean(errors(smoothed.x, truth) ** 2, axis=(0, 1)))
    assert np.all(smoothed_rmse[:4] < filtered_rmse[:4]), (smoothed_rmse, filtered_rmse)


def test_the_filters_converge_on_the_measured_states(scenario, batch):
    """After the transient the errors are small against the sensors' own noise."""
    runs, measurements, starts = batch
    truth = np.stack([r.x for r in runs])
    late = runs[0].t > 15
    for estimator in (filters.ekf, filters.ukf):
        error = errors(estimator(measurements, scenario, starts).x, truth)[:, late]
        rmse = np.sqrt(np.mean(error**2, axis=(0, 1)))
        assert rmse[0] < 0.01  # x, measured with sigma = 1 cm every 0.05 s
        assert rmse[3] < 0.02  # psi, measured with sigma = 0.02 rad every 0.08 s


def test_the_report_slips_change_the_estimate(scenario, run):
    plain = filters.ekf(
        run.measurements, scenario, run.x0_estimate, variant="report", **filters.PLAIN
    )
    slipped = filters.ekf(
        run.measurements,
        scenario,
        run.x0_estimate,
        variant="report",
        slips=("psi_dot", "ipy"),
        **filters.PLAIN,
    )
    assert np.max(np.abs(plain.x - slipped.x)) > 1e-3
    assert slipped.options.slips == ("ipy", "psi_dot")


def test_the_gate_rejects_a_gross_outlier_and_reports_it(scenario, simulated):
    # Seed 0: a run whose transient the gate lets through (on seed 3 it does not, and the
    # gated EKF diverges: see the bad-data chapter).
    run = simulated.case_study(0)
    values = run.measurements.values.copy()
    index = np.flatnonzero((run.measurements.sensors == "d_a") & (run.measurements.times > 20))[0]
    values[index] += 3.0  # a 3 m reflection
    spoiled = Measurements(run.measurements.times, run.measurements.sensors, values)
    gated = filters.ekf(spoiled, scenario, run.x0_estimate, gate=0.999, components=1)
    ungated = filters.ekf(spoiled, scenario, run.x0_estimate, **filters.PLAIN)
    assert gated.events.rejected.sum() >= 1
    j = np.flatnonzero(gated.events.time == run.measurements.times[index])[0]
    column = list(gated.events.sensors[j]).index("d_a")
    assert gated.events.rejected[j, column]
    truth = run.x[run.t > 20]
    gated_error = np.abs(gated.x[run.t > 20, 0] - truth[:, 0]).max()
    ungated_error = np.abs(ungated.x[run.t > 20, 0] - truth[:, 0]).max()
    assert gated_error < ungated_error


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"x0": np.zeros(5)}, "x0"),
        ({"x0": np.zeros((2, 6))}, "x0"),
        ({"x0": [np.nan] * 6}, "x0"),
        ({"P0": np.zeros((6, 6))}, "P0"),
        ({"P0": -np.eye(6)}, "P0"),
        ({"P0": np.eye(5)}, "P0"),
        ({"method": "rk45"}, "method"),
        ({"timing": "late"}, "timing"),
        ({"variant": "mine"}, "variant"),
        ({"slips": ("Ipz",)}, "slips"),
        ({"gate": 1.5}, "gate"),
        ({"iterations": 0}, "iterations"),
    ],
)
def test_bad_arguments_are_named(scenario, run, change, message):
    arguments = {"x0": run.x0_estimate, **change}
    with pytest.raises(ValueError, match=message):
        filters.ekf(run.measurements, scenario, **arguments)


def test_bad_inputs_of_the_ukf_and_the_smoothers_are_named(scenario, run):
    with pytest.raises(ValueError, match="alpha"):
        filters.ukf(run.measurements, scenario, run.x0_estimate, alpha=0.0)
    with pytest.raises(TypeError, match="measurements"):
        filters.ukf(run, scenario, run.x0_estimate)
    with pytest.raises(TypeError, match="scenario"):
        filters.ekf(run.measurements, "case study", run.x0_estimate)
    result = filters.ukf(run.measurements, scenario, run.x0_estimate)
    with pytest.raises(ValueError, match="rts"):
        filters.rts(result)
    with pytest.raises(TypeError, match="result"):
        filters.urts(run)


def test_samples_outside_the_scenario_or_from_unknown_sensors_are_refused(scenario, run):
    late = Measurements([0.0, scenario.duration + 1.0], ["x", "x"], [0.0, 0.0])
    with pytest.raises(ValueError, match="sample times"):
        filters.ekf(late, scenario, run.x0_estimate)
    reduced = agv.scenario.Scenario(
        "reduced", "no range", scenario.duration, scenario.inputs, scenario.input_noise_cov,
        scenario.sensors[:3], scenario.x0, scenario.P0,
    )  # fmt: skip
    with pytest.raises(ValueError, match="d_a"):
        filters.ekf(run.measurements, reduced, run.x0_estimate)


def test_the_gate_of_a_gaussian_sum_decides_for_the_whole_mixture(scenario, run):
    """On seed 3 the single gated EKF locks out good samples; the gated Gaussian sum, whose
    gate tests each sample against the mixture's predictive spread, does not, and every
    component uses the same samples."""
    single = filters.ekf(run.measurements, scenario, run.x0_estimate, gate=0.999, components=1)
    mixture = filters.ekf(run.measurements, scenario, run.x0_estimate, gate=0.999, components=9)
    assert single.events.rejected.sum() > 100
    assert mixture.events.rejected.sum() < 0.01 * len(run.measurements)
    used = mixture.components.events.used.reshape(9, *mixture.components.events.used.shape[1:])
    assert np.all(used == used[:1])
    late = run.t > 10
    assert np.max(np.abs(errors(mixture.x, run.x)[late, :3])) < 0.05


@pytest.mark.parametrize("components", [1, 3])
def test_keeping_only_the_grid_gives_the_same_estimate_and_innovations(scenario, run, components):
    options = {"components": components, "gate": 0.999}
    full = filters.ekf(run.measurements, scenario, run.x0_estimate, **options)
    grid = filters.ekf(run.measurements, scenario, run.x0_estimate, store="grid", **options)
    np.testing.assert_array_equal(grid.x, full.x)
    np.testing.assert_array_equal(grid.P, full.P)
    np.testing.assert_array_equal(grid.events.nis, full.events.nis)
    np.testing.assert_array_equal(grid.events.log_likelihood, full.events.log_likelihood)
    assert grid.events.filtered_cov is None and grid.components is None
    with pytest.raises(ValueError, match="store='all'"):
        filters.rts(grid)
    with pytest.raises(ValueError, match="store"):
        filters.ekf(run.measurements, scenario, run.x0_estimate, store="events")
