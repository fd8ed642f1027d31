"""agv.robustness: failures counted, rejected samples, and filters over spoiled batches."""

import numpy as np
import pytest

import agv
from agv import faults, metrics, robustness
from agv.filters.result import SmootherResult
from agv.measurements import Measurements
from agv.montecarlo import Configuration


def test_failures_count_nan_estimates_and_covariances_that_are_not_positive_definite():
    x = np.zeros((3, 5, 6))
    P = np.broadcast_to(np.eye(6), (3, 5, 6, 6)).copy()
    x[0, 1, 2] = np.nan
    P[1, 2] = -np.eye(6)
    P[1, 3, 0, 1] = 0.5  # not symmetric
    P[2, 4, 5, 5] = np.inf
    result = SmootherResult("rts", None, np.arange(5.0), x, P, None, None)
    counted = metrics.failures(result)
    np.testing.assert_array_equal(counted.nan, [1, 0, 1])
    np.testing.assert_array_equal(counted.not_positive_definite, [0, 2, 0])
    assert counted.total == 4
    with pytest.raises(TypeError, match="result"):
        metrics.failures(x)


@pytest.fixture(scope="module")
def batch():
    return agv.simulate_many(agv.case_study(), 4, 11, progress=False)


def test_filter_spoiled_reports_the_rejected_outliers_and_no_failures(batch):
    scenario = batch.scenario
    spoiled = faults.outliers(
        batch.measurements, np.random.default_rng(3), sensors=("d_a",), fraction=0.02,
        offset=(3.0, 4.0),
    )  # fmt: skip
    settings = {"method": "rk4", "timing": "exact", "variant": "derived"}
    configurations = {
        "gated": Configuration("ekf", {**settings, "components": 3, "gate": 0.999}),
        "plain": Configuration("ekf", {**settings, "components": 1, "gate": None}),
    }
    outcomes = robustness.filter_spoiled(batch, spoiled, configurations, workers=2)
    alone = robustness.filter_spoiled(batch, spoiled, configurations, workers=1)
    moved = faults.changed(batch.measurements, spoiled)
    gated = outcomes["gated"]
    assert gated.errors.shape == batch.x.shape and gated.rejected.shape == moved.shape
    # A 3 m offset is hundreds of the range's sigma: every one is rejected.
    assert np.all(gated.rejected[moved])
    assert not outcomes["plain"].rejected.any()
    for name, outcome in outcomes.items():
        assert outcome.failures.total == 0
        np.testing.assert_allclose(outcome.errors, alone[name].errors, rtol=0, atol=1e-12)
    # The samples' rejections are those of the filter's own events.
    result = agv.ekf(
        spoiled.run(0), scenario, batch.x0_estimate[0], components=3, gate=0.999, **settings
    )
    rejected = robustness.rejected_samples(result, spoiled.run(0))
    assert rejected.sum() == result.events.rejected.sum()
    np.testing.assert_array_equal(rejected, gated.rejected[0])


def test_filter_spoiled_refuses_other_runs_and_smoothers(batch):
    configuration = {"EKF": Configuration("ekf", {"components": 1, "gate": None})}
    with pytest.raises(ValueError, match="measurements"):
        robustness.filter_spoiled(batch, batch.measurements.run(0), configuration)
    with pytest.raises(ValueError, match="configurations"):
        robustness.filter_spoiled(
            batch, batch.measurements, {"RTS": Configuration("ekf", smooth=True)}
        )
    with pytest.raises(ValueError, match="x0"):
        robustness.filter_spoiled(batch, batch.measurements, configuration, x0=np.zeros(6))
    with pytest.raises(ValueError, match="workers"):
        robustness.filter_spoiled(batch, batch.measurements, configuration, workers=0)


def test_filter_cases_equals_one_filter_spoiled_per_case(batch):
    settings = {"method": "rk4", "timing": "exact", "variant": "derived"}
    configurations = {
        "gated": Configuration("ekf", {**settings, "components": 3, "gate": 0.999}),
        "plain": Configuration("ekf", {**settings, "components": 1, "gate": None}),
    }
    spoiled = faults.outage(batch.measurements, sensors=("x", "d_a"), start=5.0, end=7.0)
    wrong = batch.x0_estimate + 0.2 * np.eye(6)[2]
    cases = {
        "clean": (batch.measurements, None, ["plain", "gated"]),
        "outage": (spoiled, wrong, ["gated"]),
        "first two": (
            Measurements(spoiled.times, spoiled.sensors, spoiled.values[:2]),
            None,
            ["plain"],
        ),
    }
    together = robustness.filter_cases(batch, cases, configurations, workers=2)
    assert list(together) == ["clean", "outage", "first two"]
    assert list(together["clean"]) == ["plain", "gated"] and list(together["outage"]) == ["gated"]
    for case, (measurements, x0, names) in cases.items():
        chosen = {name: configurations[name] for name in names}
        alone = robustness.filter_spoiled(batch, measurements, chosen, x0=x0)
        for name in names:
            mine, its = together[case][name], alone[name]
            assert mine.errors.shape == (measurements.values.shape[0], *batch.x.shape[1:])
            np.testing.assert_allclose(mine.errors, its.errors, rtol=0, atol=1e-12)
            np.testing.assert_allclose(mine.variances, its.variances, rtol=0, atol=1e-15)
            np.testing.assert_array_equal(mine.rejected, its.rejected)
            np.testing.assert_array_equal(mine.failures.nan, its.failures.nan)
    with pytest.raises(ValueError, match="cases"):
        robustness.filter_cases(
            batch, {"clean": (batch.measurements, None, ["UKF"])}, configurations
        )
    with pytest.raises(ValueError, match="cases"):
        robustness.filter_cases(batch, {"clean": (batch.measurements, None)}, configurations)
    with pytest.raises(ValueError, match="x0"):
        robustness.filter_cases(
            batch, {"clean": (batch.measurements, np.zeros(6), ["plain"])}, configurations
        )
