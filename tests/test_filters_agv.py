"""The estimators on the AGV's case study: covariances, smoothing, timelines, bad input."""

import numpy as np
import pytest
from scipy.optimize import least_squares
from scipy.stats import chi2, norm

import agv
from agv import filters, metrics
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


#: Seeds of the ensembles of the statistical tests: ENSEMBLES of RUNS runs each.
ENSEMBLES, RUNS = 5, 20
#: False-alarm probability of each statistical test over all its comparisons.
FALSE_ALARM = 1e-3


@pytest.fixture(scope="module")
def batch(scenario):
    """Seeds 0 to 99, integrated together (each within 1e-6 m of its single run)."""
    return agv.simulate_batch(scenario, range(ENSEMBLES * RUNS), progress=False)


def first_runs(batch, count):
    """The first ``count`` runs of ``batch``: their samples, starts and truths."""
    measurements = batch.measurements
    values = measurements.values[:count]
    return (
        Measurements(measurements.times, measurements.sensors, values),
        batch.x0_estimate[:count],
        batch.x[:count],
    )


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


@pytest.fixture(scope="module")
def plain(scenario, run):
    """The plain EKF of ``run``, one step and iterated (three Gauss-Newton steps)."""
    return {
        name: filters.ekf(
            run.measurements, scenario, run.x0_estimate, iterations=iterations, **filters.PLAIN
        )
        for name, iterations in (("ekf", 1), ("iterated", 3))
    }


def test_the_result_is_on_the_runs_grid(run, plain):
    result = plain["ekf"]
    np.testing.assert_array_equal(result.t, run.t)
    assert result.x.shape == run.x.shape and result.P.shape == (*run.x.shape, 6)
    # The estimate at a grid time is the filtered moment of that time's event.
    events = result.events
    np.testing.assert_array_equal(events.time[result.grid_events], run.t)
    np.testing.assert_array_equal(result.x, events.filtered_mean[result.grid_events, :6])


def test_exact_timing_has_an_event_per_distinct_sample_time(scenario, run, plain):
    exact = plain["ekf"]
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
    measurements, starts, truth = first_runs(batch, RUNS)
    result = getattr(filters, estimator)(measurements, scenario, starts, **filters.PLAIN)
    smoothed = getattr(filters, smoother)(result)
    filtered_rmse = np.sqrt(np.mean(errors(result.x, truth) ** 2, axis=(0, 1)))
    smoothed_rmse = np.sqrt(np.mean(errors(smoothed.x, truth) ** 2, axis=(0, 1)))
    assert np.all(smoothed_rmse[:4] < filtered_rmse[:4]), (smoothed_rmse, filtered_rmse)


@pytest.fixture(scope="module")
def nees(scenario, batch):
    """Each plain filter's NEES of every run of ``batch``, shape (runs, K + 1)."""
    values = {}
    for estimator in (filters.ekf, filters.ukf):
        result = estimator(
            batch.measurements, scenario, batch.x0_estimate, store="grid", **filters.PLAIN
        )
        values[estimator.__name__] = metrics.nees(errors(result.x, batch.x), result.P)
    return values


@pytest.mark.parametrize("estimator", ["ekf", "ukf"])
@pytest.mark.parametrize("ensemble", range(ENSEMBLES))
def test_after_the_transient_the_filters_are_consistent(batch, nees, estimator, ensemble):
    """After 15 s the NEES averaged over 20 runs stays in its chi-square band at every grid
    time. A consistent filter's average is chi2(6 N) / N; each of the 300 times is tested
    at FALSE_ALARM / 300 (Bonferroni), so the test's false alarm is FALSE_ALARM at most.
    Too large and too small are both wrong: R or Q mistuned by a factor of 100 either way
    takes the average out of the band (Q x 100 to about 3.2, R x 100 to 2.9, Q / 100 and
    R / 100 above 200), and so would a covariance that does not follow the errors."""
    late = batch.t > 15
    times = int(late.sum())
    band = chi2.ppf([FALSE_ALARM / (2 * times), 1 - FALSE_ALARM / (2 * times)], 6 * RUNS) / RUNS
    runs = slice(ensemble * RUNS, (ensemble + 1) * RUNS)
    average = nees[estimator][runs, late].mean(axis=0)
    assert np.all((average >= band[0]) & (average <= band[1])), (average.min(), average.max())


#: The report's filter and the first step away from it, as the Monte Carlo chapter runs them.
REPORTS = {
    "listing": {**filters.REPORT, "slips": filters.SLIPS},
    "configuration": dict(filters.REPORT),
    "derived, Euler, tick": {**filters.REPORT, "variant": "derived"},
}


@pytest.fixture(scope="module")
def reports_nees(scenario, batch):
    """The averaged NEES from 5 s on of each of REPORTS, for each ensemble of ``batch``."""
    after = batch.t >= 5
    means = {}
    for name, options in REPORTS.items():
        result = filters.ekf(batch.measurements, scenario, batch.x0_estimate, store="grid",
                             **options)  # fmt: skip
        nees = metrics.nees(errors(result.x, batch.x), result.P)[:, after]
        means[name] = nees.reshape(ENSEMBLES, RUNS, -1).mean(axis=(1, 2))
    return means


@pytest.mark.parametrize("name", REPORTS)
def test_the_reports_filters_are_far_outside_the_nees_band(reports_nees, name):
    """The Monte Carlo chapter's verdict on the report's filter, on five ensembles of 20
    runs: from 5 s on the averaged NEES is more than ten times the upper end of its band
    (7.6 for 20 runs; the time average of values inside the band cannot exceed it). The
    listing's is more than 100 x 6, as the chapter says of it. Measured: about 3.6e5, 1.2e4
    and 290."""
    upper = metrics.chi2_band(6, RUNS)[1]
    floor = 600 if name == "listing" else 10 * upper
    assert np.all(reports_nees[name] > floor), reports_nees[name]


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


def map_point(result, measurements, time):
    """The minimiser of the one-step MAP cost at the event at ``time`` of ``result``,
    ``J(x) = |x - m|^2_P / 2 + |z - h(x)|^2_R / 2`` with the event's predicted moments
    (m, P) (the state's block of the augmented ones: the samples depend on x alone), found
    by ``scipy.optimize.least_squares``; with the filtered mean and the prior's ``P``."""
    j = np.flatnonzero(result.events.time == time)[0]
    mean = result.events.predicted_mean[j, :6]
    cov = result.events.predicted_cov[j, :6, :6]
    chosen = np.flatnonzero(measurements.times == time)
    sensors = measurements.sensors[chosen]
    values = measurements.values[chosen]
    std = np.sqrt([result.scenario.sensor(name).variance for name in sensors])
    root = np.linalg.cholesky(cov)
    angle = sensors == "psi"

    def residuals(x):
        misfit = values - agv.model.measure(x, sensors)
        misfit[angle] = wrap(misfit[angle])
        return np.concatenate([np.linalg.solve(root, x - mean), misfit / std])

    solution = least_squares(residuals, mean, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return solution.x, result.events.filtered_mean[j, :6], cov


@pytest.mark.parametrize("time", [5.0, 6.0])
def test_the_iterated_update_minimises_the_one_step_map_cost(run, plain, time):
    """Three Gauss-Newton iterations (``iterations=3``) reach the MAP cost's minimiser to
    1e-6 in the prior's metric at events with every sensor, where the one-step EKF's
    update is more than 1e-4 from the minimiser of its own cost (measured: 4e-4 and 1e-2).
    Gauss-Newton without a line search is not sure to get there in three steps: in the
    first 3 s, with the vehicle within 0.5 m of the range's beacon, it does not (measured:
    6e-4 at 0.4 s, 0.03 at 2.4 s)."""

    def distance(a, b, cov):
        return np.sqrt((a - b) @ np.linalg.solve(cov, a - b))

    minimiser, updated, cov = map_point(plain["iterated"], run.measurements, time)
    assert distance(updated, minimiser, cov) < 1e-6
    minimiser, updated, cov = map_point(plain["ekf"], run.measurements, time)
    assert distance(updated, minimiser, cov) > 1e-4


@pytest.fixture(scope="module")
def spoiled(scenario, batch):
    """The first ENSEMBLES runs with a 3 m reflection on the first range sample after 20 s,
    filtered by the default filter (a gated Gaussian sum of 9) and by the plain one."""
    measurements, starts, truth = first_runs(batch, ENSEMBLES)
    index = np.flatnonzero((measurements.sensors == "d_a") & (measurements.times > 20))[0]
    values = measurements.values.copy()
    values[:, index] += 3.0
    spoiled = Measurements(measurements.times, measurements.sensors, values)
    gated = filters.ekf(spoiled, scenario, starts)
    ungated = filters.ekf(spoiled, scenario, starts, **filters.PLAIN)
    return measurements.times[index], truth, gated, ungated


@pytest.mark.parametrize("index", range(ENSEMBLES))
def test_the_gate_rejects_a_gross_outlier_and_reports_it(spoiled, index):
    """The default's gate tests each sample against the mixture's predictive spread. (A
    single gated EKF, ``components=1``, is no principled setting here: on some runs it is
    overconfident through the reversal, its NEES in the hundreds from 5 to 7 s, and the
    gate then locks it out of the good samples for the rest of the run; see below.)"""
    time, truth, gated, ungated = spoiled
    j = np.flatnonzero(gated.events.time == time)[0]
    column = list(gated.events.sensors[j]).index("d_a")
    assert gated.events.rejected[index, j, column]
    # A 3 m reflection is 300 of the range's standard deviations: no other sample is
    # rejected with it, and the rest of the run's samples are used (the gate's false
    # alarm is 0.1 % a sample if the mixture is consistent; at most 1 % are allowed).
    assert gated.events.rejected[index, j].sum() == 1
    assert gated.events.rejected[index].sum() < 0.01 * gated.events.dof[index].sum()
    after = gated.t > 20
    gated_error = np.abs(gated.x[index, after, 0] - truth[index, after, 0]).max()
    ungated_error = np.abs(ungated.x[index, after, 0] - truth[index, after, 0]).max()
    assert gated_error < ungated_error
    # Every component of the mixture used the same samples.
    components = gated.options.components
    used = gated.components.events.used
    used = used.reshape(-1, components, *used.shape[1:])[index]
    assert np.all(used == used[:1])
    # After 10 s the errors stay within the mixture's own spread: each of 3 states at
    # each of 401 grid times within z standard deviations, z at FALSE_ALARM / (2 x 1203).
    late = gated.t >= 10
    error = errors(gated.x[index, late], truth[index, late])[:, :3]
    std = np.sqrt(np.diagonal(gated.P[index, late], axis1=-2, axis2=-1)[:, :3])
    z = norm.isf(FALSE_ALARM / (2 * error.size))
    assert np.all(np.abs(error) <= z * std), np.max(np.abs(error) / std)


def test_a_single_gated_ekf_locks_out_on_seed_3(scenario, run):
    """The example of the bad-data chapter: on seed 3 the single EKF is overconfident
    through the reversal (its NEES in the hundreds from 5 to 7 s), the gate rejects a good
    position sample at 5.95 s, the error grows while the covariance does not, and from
    then on nearly every position sample is rejected; the gated Gaussian sum uses them."""
    single = filters.ekf(run.measurements, scenario, run.x0_estimate, gate=0.999, components=1)
    rejected = single.events.rejected & (single.events.sensors == "x")
    assert rejected.sum() > 0.5 * (run.measurements.sensors == "x").sum()
    late = run.t > 10
    assert np.max(np.abs(errors(single.x, run.x)[late, :2])) > 0.5  # metres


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
