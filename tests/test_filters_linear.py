"""On a linear-Gaussian model every estimator is exact: checked against batch conditioning.

The reference (tests/linear_reference.py) conditions the Gaussian prior of the initial
state and of every step's noise on the samples in one batch solve. The filtered estimate
at a grid time is the posterior given the samples up to it; the smoothed one the
posterior given all. The EKF and the UKF must equal the first, the RTS and unscented RTS
smoothers the second, to 1e-9.
"""

import numpy as np
import pytest
from linear_reference import (
    batch_posterior,
    linear_case,
    marginal_log_likelihood,
    state_maps,
    use_times,
)
from scipy.stats import chi2

from agv import filters
from agv.measurements import Measurements
from agv.scenario import Scenario


@pytest.fixture(scope="module", params=["exact", "tick"])
def case(request):
    system, scenario, measurements, x0 = linear_case()
    timing = request.param
    tick = timing == "tick"
    use_time = use_times(scenario, measurements, tick)
    maps = state_maps(system, scenario, np.union1d(scenario.grid, use_time), tick)
    reference = (system, scenario, measurements, x0, maps, use_time)
    filtered = [batch_posterior(*reference, t) for t in scenario.grid]
    return {
        "timing": timing,
        "args": (measurements, scenario, x0),
        "system": system,
        "filtered": (
            np.concatenate([f[0] for f in filtered]),
            np.concatenate([f[1] for f in filtered]),
        ),
        "smoothed": batch_posterior(*reference, None),
    }


def run(case, estimator):
    options = {"timing": case["timing"], "gate": None, "system": case["system"]}
    return estimator(*case["args"], **options, components=1)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_filters_equal_the_batch_posterior_given_the_past(case, estimator):
    result = run(case, estimator)
    mean, cov = case["filtered"]
    np.testing.assert_allclose(result.x, mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.P, cov, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize(
    ("estimator", "smoother"),
    [(filters.ekf, filters.rts), (filters.ukf, filters.urts)],
    ids=["rts", "urts"],
)
def test_smoothers_equal_the_batch_posterior_given_everything(case, estimator, smoother):
    result = smoother(run(case, estimator))
    mean, cov = case["smoothed"]
    np.testing.assert_allclose(result.x, mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.P, cov, rtol=1e-9, atol=1e-10)


def test_the_iterated_ekf_is_the_kalman_filter_on_a_linear_model(case):
    """With a linear h every relinearisation gives the same H and the residual
    ``z - h(x_i) - H (x^- - x_i) = z - H x^-``: three iterations are one Kalman update."""
    kalman = run(case, filters.ekf)
    iterated = filters.ekf(*case["args"], timing=case["timing"], gate=None, components=1,
                           system=case["system"], iterations=3)  # fmt: skip
    assert iterated.name == "iekf" and iterated.options.iterations == 3
    np.testing.assert_allclose(iterated.x, kalman.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(iterated.P, kalman.P, rtol=0, atol=1e-12)
    np.testing.assert_allclose(iterated.x, case["filtered"][0], rtol=1e-9, atol=1e-9)


def test_the_reference_is_not_trivial(case):
    """The samples move the estimate: filtered and smoothed differ, and both from the prior."""
    filtered, smoothed = case["filtered"][0], case["smoothed"][0]
    assert np.max(np.abs(filtered - smoothed)) > 0.05
    assert np.min(np.linalg.eigvalsh(case["filtered"][1][-1])) > 0


@pytest.fixture(scope="module")
def exact_maps():
    system, scenario, measurements, _ = linear_case()
    use_time = use_times(scenario, measurements, tick=False)
    return state_maps(system, scenario, np.union1d(scenario.grid, use_time), tick=False)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_a_sample_missing_in_one_run_of_a_batch_is_skipped_in_that_run_only(estimator, exact_maps):
    system, scenario, measurements, x0 = linear_case()
    values = np.stack([measurements.values, measurements.values + 0.1])
    values[0, [3, 10, 11]] = np.nan  # missing in run 0 only
    batch = Measurements(measurements.times, measurements.sensors, values)
    result = estimator(batch, scenario, np.stack([x0, -x0]), gate=None, system=system, components=1)
    for r, start in enumerate((x0, -x0)):
        reference = (system, scenario, batch.run(r), start, exact_maps, measurements.times)
        mean, cov = batch_posterior(*reference, scenario.grid[-1])
        np.testing.assert_allclose(result.x[r, -1], mean[0], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(result.P[r, -1], cov[0], rtol=1e-9, atol=1e-10)
    # The missing samples show as unused, with no innovation, in run 0 only.
    assert result.events.dof[0].sum() == result.events.dof[1].sum() - 3
    assert np.isnan(
        result.events.innovation[0][result.events.used[1] & ~result.events.used[0]]
    ).all()


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_the_events_log_likelihoods_add_up_to_the_data_likelihood(estimator, exact_maps):
    system, scenario, measurements, x0 = linear_case()
    result = estimator(measurements, scenario, x0, system=system, **filters.PLAIN)
    expected = marginal_log_likelihood(system, scenario, measurements, x0, exact_maps)
    assert result.events.log_likelihood.sum() == pytest.approx(expected, rel=1e-10)


def test_split_keeps_the_first_two_moments():
    for count in (1, 3, 9, 15):
        means, weights, std = filters.mixture.split(count)
        assert weights.sum() == pytest.approx(1.0)
        assert np.sum(weights * means) == pytest.approx(0.0, abs=1e-15)
        assert np.sum(weights * (means**2 + std**2)) == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError, match="components"):
        filters.mixture.split(0)
    with pytest.raises(TypeError, match="components"):
        filters.mixture.split(2.0)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_a_gaussian_sum_weighs_its_components_by_their_exact_evidence(estimator, exact_maps):
    """On a linear model each component is exact, so its final weight must be its prior
    weight times the data's likelihood under it, normalised, and the mixture's mean the
    weighted posterior means."""
    system, scenario, measurements, x0 = linear_case()
    count = 3
    result = estimator(measurements, scenario, x0, system=system, components=count, gate=None)
    means, prior, std = filters.mixture.split(count)
    P0 = scenario.P0
    sigma = np.sqrt(P0[2, 2])
    direction = P0[:, 2] / P0[2, 2]
    component_P0 = P0 - (1 - std**2) * P0[2, 2] * np.outer(direction, direction)
    log_evidence, posterior_means, smoothed_means = [], [], []
    for mean in means:
        start = x0 + sigma * mean * direction
        part = Scenario(
            "part", "a component", scenario.duration, scenario.inputs,
            scenario.input_noise_cov, scenario.sensors, scenario.x0, component_P0,
        )  # fmt: skip
        log_evidence.append(marginal_log_likelihood(system, part, measurements, start, exact_maps))
        reference = (system, part, measurements, start, exact_maps, measurements.times)
        posterior_means.append(batch_posterior(*reference, scenario.grid[-1])[0][0])
        smoothed_means.append(batch_posterior(*reference, None)[0])
    logs = np.log(prior) + np.array(log_evidence)
    expected = np.exp(logs - logs.max())
    expected /= expected.sum()
    np.testing.assert_allclose(result.weights[:, -1], expected, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(
        result.x[-1], expected @ np.array(posterior_means), rtol=1e-8, atol=1e-9
    )
    # Smoothed: each component's smoothed density, weighed with the final weights.
    smoothed = (filters.rts if estimator is filters.ekf else filters.urts)(result)
    np.testing.assert_allclose(
        smoothed.x, np.einsum("c,ckn->kn", expected, np.array(smoothed_means)), rtol=1e-8, atol=1e-9
    )


#: The gate's probability in the tests of its threshold, and that threshold: a sample is
#: rejected when its squared innovation exceeds chi2.ppf(GATE, 1) innovation variances.
GATE = 0.999
THRESHOLD = chi2.ppf(GATE, 1)


def samples_at_the_start(measurements, sensor, offset):
    """The samples with every one at t = 0 on its prediction except ``sensor``'s, moved by
    ``offset``; the mean of the prior is zero, so the prediction is zero."""
    values = measurements.values.copy()
    first = measurements.times == 0
    values[first] = 0.0
    values[first & (measurements.sensors == sensor)] = offset
    return Measurements(measurements.times, measurements.sensors, values)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
@pytest.mark.parametrize(("factor", "inside"), [(1 - 1e-6, True), (1 + 1e-6, False)])
def test_the_gate_is_at_its_threshold(estimator, factor, inside):
    """A sample at (1 -+ 1e-6) times the threshold of its own innovation variance
    ``S = c P0 c^T + r`` (the prior's, at t = 0) is used, or rejected."""
    system, scenario, measurements, _ = linear_case()
    row, variance = system.C["x"], scenario.sensor("x").variance
    innovation_variance = row @ scenario.P0 @ row + variance
    offset = np.sqrt(factor * THRESHOLD * innovation_variance)
    spoiled = samples_at_the_start(measurements, "x", offset)
    result = estimator(spoiled, scenario, np.zeros(6), system=system, gate=GATE, components=1)
    column = list(result.events.sensors[0]).index("x")
    assert result.events.used[0, column] == inside
    assert result.events.rejected[0, column] == (not inside)
    assert result.events.used[0].sum() == 3 + inside  # the other samples are on their mean


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
@pytest.mark.parametrize(("factor", "inside"), [(1 - 1e-6, True), (1 + 1e-6, False)])
def test_the_gate_of_a_gaussian_sum_is_at_the_threshold_of_the_mixtures_spread(
    estimator, factor, inside
):
    """A Gaussian sum gates a sample against its predictive distribution, the mixture of
    the components' ``N(c m_k, c P_k c^T + r)`` with the prior weights ``w_k``: mean
    ``sum w_k c m_k`` and variance ``sum w_k (c P_k c^T + r + (c m_k - mean)^2)``. At
    (1 -+ 1e-6) times the threshold of that variance every component uses the sample, or
    none does; a gate on each component's own variance would reject it at 1 - 1e-6."""
    system, scenario, measurements, _ = linear_case()
    count = 3
    means, weights, std = filters.mixture.split(count)
    P0 = scenario.P0
    direction = P0[:, 2] / P0[2, 2]
    component_P0 = P0 - (1 - std**2) * P0[2, 2] * np.outer(direction, direction)
    row, variance = system.C["d_a"], scenario.sensor("d_a").variance
    predicted = np.sqrt(P0[2, 2]) * means * (row @ direction)
    mixture_mean = weights @ predicted
    own = row @ component_P0 @ row + variance
    spread = weights @ (own + (predicted - mixture_mean) ** 2)
    offset = mixture_mean + np.sqrt(factor * THRESHOLD * spread)
    assert np.max(np.abs(offset - predicted) / np.sqrt(own)) > 1.01 * np.sqrt(THRESHOLD)
    spoiled = samples_at_the_start(measurements, "d_a", offset)
    result = estimator(spoiled, scenario, np.zeros(6), system=system, gate=GATE, components=count)
    column = list(result.events.sensors[0]).index("d_a")
    assert result.events.rejected[0, column] == (not inside)
    used = result.components.events.used[:, 0, column]
    assert used.shape == (count,) and np.all(used == inside)
