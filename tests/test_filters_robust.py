"""The configuration that cannot lock itself out (``agv.filters.ROBUST``), part by part.

The prior's split along the heading and ``y`` keeps its mean and covariance; the reopening
gate opens after exactly ``k`` samples outside; a rejected sample weighs a component by
its clutter density; the reduction of a Gaussian sum keeps its moments when it merges and
changes no run's estimate by padding another's; the options that need a gate or a sum say
so.
"""

import dataclasses

import numpy as np
import pytest
from scipy.special import logsumexp

import agv
from agv import filters
from agv.filters.gate import ReopeningGate
from agv.filters.mixture import clutter_log_likelihood, split_prior
from agv.filters.reduction import reduce, symmetric_divergence
from agv.filters.timeline import Event


def random_cov(rng, n):
    root = rng.normal(size=(n, n))
    return root @ root.T + n * np.eye(n)


def moments(weights, means, covs):
    """A mixture's mean and covariance, summed term by term."""
    mean = sum(w * m for w, m in zip(weights, means, strict=True))
    cov = sum(
        w * (c + np.outer(m - mean, m - mean)) for w, m, c in zip(weights, means, covs, strict=True)
    )
    return mean, cov


@pytest.mark.parametrize(("heading", "lateral"), [(9, 3), (5, 5), (1, 3), (9, 1)])
def test_the_split_along_heading_and_y_keeps_the_priors_moments(heading, lateral):
    rng = np.random.default_rng(3)
    P0 = random_cov(rng, 6)  # correlated: the offsets must follow P0's columns
    x0 = rng.normal(size=(2, 6))
    means, cov, mixture = split_prior(x0, P0, heading, batch=True, lateral=lateral)
    assert mixture.size == heading * lateral
    assert mixture.weights.sum() == pytest.approx(1.0)
    for run in range(2):
        components = mixture.split(means)[run]
        mean, total = moments(mixture.weights, components, [cov] * mixture.size)
        np.testing.assert_allclose(mean, x0[run], atol=1e-12)
        np.testing.assert_allclose(total, P0, rtol=1e-12, atol=1e-12)
    np.linalg.cholesky(cov)


def test_the_lateral_split_narrows_y_by_its_ratio():
    P0 = agv.case_study().P0
    _, cov, _ = split_prior(np.zeros((1, 6)), P0, 9, batch=False, lateral=3)
    ratios = np.sqrt(np.diag(cov) / np.diag(P0))
    expected = np.ones(6)
    expected[1] = filters.mixture.LATERAL_RATIO
    expected[2] = filters.mixture.COMPONENT_RATIO
    np.testing.assert_allclose(ratios, expected, rtol=1e-12)


class Outside:
    """An inner gate that rejects every present sample whose innovation is positive."""

    def select(self, event, values, innovation, innovation_cov):
        present = ~np.isnan(values)
        rejected = present & (innovation > 0)
        return present & ~rejected, rejected


def event(*sensors):
    return Event(0.0, False, (), np.arange(len(sensors)), sensors, np.ones(len(sensors)))


def ask(gate, sensors, values, innovation):
    values = np.asarray(values, dtype=float)[None]
    innovation = np.asarray(innovation, dtype=float)[None]
    used, rejected = gate.select(event(*sensors), values, innovation, np.eye(len(sensors))[None])
    return used[0], rejected[0]


@pytest.mark.parametrize("after", [1, 3, 7])
def test_the_gate_reopens_after_exactly_k_samples_outside_and_stays_open(after):
    gate = ReopeningGate(Outside(), after)
    for _ in range(after):
        used, rejected = ask(gate, ("x",), [0.0], [1.0])
        assert rejected.all() and not used.any()
    for _ in range(3):  # open until a sample falls inside
        used, rejected = ask(gate, ("x",), [0.0], [1.0])
        assert used.all() and not rejected.any()
    used, _ = ask(gate, ("x",), [0.0], [-1.0])  # inside: the count starts again
    assert used.all()
    used, rejected = ask(gate, ("x",), [0.0], [1.0])
    assert rejected.all()


def test_a_missing_sample_neither_counts_nor_resets_and_sensors_count_apart():
    gate = ReopeningGate(Outside(), 2)
    ask(gate, ("x", "psi"), [0.0, 0.0], [1.0, -1.0])
    ask(gate, ("x",), [np.nan], [1.0])  # missing: x's count stays at 1
    used, rejected = ask(gate, ("x", "psi"), [0.0, 0.0], [1.0, 1.0])
    assert rejected.tolist() == [True, True]  # x's second, psi's first
    used, rejected = ask(gate, ("x", "psi"), [0.0, 0.0], [1.0, 1.0])
    assert used.tolist() == [True, False]  # x reopens after 2; psi has 2 now
    used, _ = ask(gate, ("psi",), [0.0], [1.0])
    assert used.all()


def test_the_reopening_count_follows_the_stacked_runs():
    gate = ReopeningGate(Outside(), 1)
    values, innovation = np.zeros((2, 1)), np.array([[1.0], [-1.0]])
    gate.select(event("x"), values, innovation, np.ones((2, 1, 1)))
    gate.reorder(np.array([1, 0, 0]))  # run 0 moved to rows 1 and 2
    used, _ = gate.select(event("x"), np.zeros((3, 1)), np.ones((3, 1)), np.ones((3, 1, 1)))
    assert used[:, 0].tolist() == [False, True, True]


def test_bad_reopening_counts_are_named():
    for bad in (0, -2):
        with pytest.raises(ValueError, match="after"):
            ReopeningGate(Outside(), bad)
    with pytest.raises(TypeError, match="after"):
        ReopeningGate(Outside(), 2.5)


def test_a_rejected_sample_weighs_its_component_by_the_clutter_density():
    rejected = np.array([[True, False, True], [False, False, False], [True, True, True]])
    densities = {"a": np.log(0.1), "b": np.log(0.2), "c": np.log(0.5)}
    found = clutter_log_likelihood(rejected, ("a", "b", "c"), densities)
    np.testing.assert_allclose(found, [np.log(0.05), 0.0, np.log(0.01)], rtol=1e-14)


def test_clutter_makes_refusing_the_data_cost_a_component_what_it_should():
    """Two components, one predicting a reading at 0 and one at 5 (unit variance), see a
    reading at 5: the first rejects it. The weight ratio must be the clutter density over
    the second's Gaussian density of its innovation 0."""
    density = 0.01
    mixture = filters.mixture.Mixture(1, np.array([0.5, 0.5]), batch=False)
    weights = filters.mixture.MixtureWeights(mixture)
    log_likelihood = np.array([0.0, -0.5 * np.log(2 * np.pi)])  # the first used nothing
    rejected = np.array([[True], [False]])
    weights.absorb(
        log_likelihood + clutter_log_likelihood(rejected, ("x",), {"x": np.log(density)})
    )
    w = weights.normalised()[0]
    assert w[0] / w[1] == pytest.approx(density * np.sqrt(2 * np.pi), rel=1e-12)


def test_the_symmetric_divergence_is_the_closed_form_in_one_dimension():
    m1, s1, m2, s2 = 0.3, 0.7, -0.4, 1.6

    def kl(ma, sa, mb, sb):
        return np.log(sb / sa) + (sa**2 + (ma - mb) ** 2) / (2 * sb**2) - 0.5

    found = symmetric_divergence(
        np.array([[m1]]), np.array([[[s1**2]]]), np.array([[m2]]), np.array([[[s2**2]]]), ()
    )
    assert found[0] == pytest.approx(kl(m1, s1, m2, s2) + kl(m2, s2, m1, s1), rel=1e-12)
    turned = symmetric_divergence(
        np.array([[np.pi - 0.1]]),
        np.eye(1)[None],
        np.array([[-np.pi + 0.1]]),
        np.eye(1)[None],
        (0,),
    )
    assert turned[0] == pytest.approx(0.2**2, rel=1e-9)  # 0.2 apart across the wrap


def sums(rng, runs=3, count=6, n=4, spread=0.05):
    means = rng.normal(scale=spread, size=(runs, count, n))
    covs = np.stack([[random_cov(rng, n) for _ in range(count)] for _ in range(runs)])
    log_weights = rng.normal(size=(runs, count))
    return log_weights, means, covs


def mixture_moments(log_weights, means, covs):
    out = []
    for lw, m, c in zip(log_weights, means, covs, strict=True):
        alive = np.isfinite(lw)
        w = np.exp(lw[alive] - logsumexp(lw[alive]))
        out.append(moments(w, m[alive], c[alive]))
    return out


@pytest.mark.parametrize("threshold", [0.5, 5.0, 1e9])
def test_merging_keeps_every_sums_mean_and_covariance(threshold):
    rng = np.random.default_rng(5)
    log_weights, means, covs = sums(rng)
    before = mixture_moments(log_weights, means, covs)
    reduced = reduce(log_weights, means, covs, prune=None, merge=threshold)
    after = mixture_moments(reduced.log_weights, reduced.means, reduced.covs)
    for (m0, c0), (m1, c1) in zip(before, after, strict=True):
        np.testing.assert_allclose(m1, m0, atol=1e-12)
        np.testing.assert_allclose(c1, c0, rtol=1e-12, atol=1e-12)
    total = logsumexp(log_weights, axis=1)
    kept = [logsumexp(lw[np.isfinite(lw)]) for lw in reduced.log_weights]
    np.testing.assert_allclose(kept, total, rtol=1e-12)
    if threshold == 1e9:
        assert reduced.log_weights.shape[1] == 1


def test_pruning_drops_the_light_components_and_pads_with_the_heaviest():
    rng = np.random.default_rng(6)
    log_weights, means, covs = sums(rng, runs=2, count=4)
    log_weights[0] = np.log([0.5, 1e-12, 0.3, 0.2])
    log_weights[1] = np.log([1e-12, 0.999999, 1e-12, 1e-6])
    reduced = reduce(log_weights, means, covs, prune=1e-9, merge=None)
    assert reduced.source.tolist() == [[0, 2, 3], [1, 3, 1]]
    assert np.isneginf(reduced.log_weights[1, 2])
    np.testing.assert_array_equal(reduced.means[1, 2], means[1, 1])
    np.testing.assert_array_equal(reduced.covs[0], covs[0, [0, 2, 3]])


def short_case():
    scenario = dataclasses.replace(agv.case_study(), duration=4.0)
    batch = agv.simulate_batch(scenario, [0, 1], start="prior", progress=False)
    x0 = batch.x0_estimate.copy()
    x0[1, 2] += 10 * np.sqrt(scenario.P0[2, 2])  # run 1 starts far off: it keeps more
    return scenario, batch, x0


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_a_reduced_sum_is_each_runs_own_whatever_runs_share_its_batch(estimator):
    """A batch's sums are padded to the largest; the padding must change no run's
    estimate, and the weights of the prior's components must sum to one."""
    scenario, batch, x0 = short_case()
    both = estimator(batch.measurements, scenario, x0, store="grid", **filters.ROBUST)
    for run in (0, 1):
        alone = estimator(
            batch.measurements.run(run), scenario, x0[run], store="grid", **filters.ROBUST
        )
        np.testing.assert_allclose(both.x[run], alone.x, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(both.P[run], alone.P, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(both.weights.sum(axis=1), 1.0, rtol=1e-12)
    alive = (both.weights[:, :, -1] > 0).sum(axis=1)
    assert alive.max() < 27  # the sums were reduced
    assert np.all(np.isfinite(both.x))


def test_a_reduced_sum_keeps_no_components_and_says_it_cannot_be_smoothed():
    scenario, batch, x0 = short_case()
    result = filters.ekf(batch.measurements.run(0), scenario, x0[0], **filters.ROBUST)
    assert result.components is None
    with pytest.raises(ValueError, match="merged or pruned"):
        filters.rts(result)


def test_without_reduction_the_robust_options_keep_the_components_run():
    scenario, batch, x0 = short_case()
    settings = {**filters.ROBUST, "merge": None, "prune": None}
    result = filters.ekf(batch.measurements.run(0), scenario, x0[0], **settings)
    assert result.components.x.shape[0] == 27
    smoothed = filters.rts(result)
    assert np.all(np.isfinite(smoothed.x))


@pytest.mark.parametrize(
    ("settings", "named"),
    [
        ({"reopen": 3, "gate": None}, "reopen"),
        ({"reopen": 0}, "reopen"),
        ({"clutter": {"x": 0.1}, "gate": None}, "clutter"),
        ({"clutter": {"x": 0.1}, "components": 1}, "clutter"),
        ({"clutter": {"x": -1.0}}, "clutter"),
        ({"merge": 0.1, "components": 1}, "merge"),
        ({"merge": -0.1}, "merge"),
        ({"prune": 1.5}, "prune"),
        ({"prune": 1e-9, "components": 1}, "prune"),
        ({"lateral_components": 0}, "lateral_components"),
    ],
)
def test_options_that_need_a_gate_or_a_sum_say_so(settings, named):
    scenario = agv.case_study()
    run = agv.simulate(dataclasses.replace(scenario, duration=0.2), 0)
    with pytest.raises(ValueError, match=named):
        filters.ekf(run.measurements, scenario, run.x0_estimate, **settings)


def test_a_clutter_density_for_every_sensor_the_data_have_is_needed():
    scenario = agv.case_study()
    run = agv.simulate(dataclasses.replace(scenario, duration=0.2), 0)
    with pytest.raises(ValueError, match=r"clutter has no density.*psi"):
        filters.ekf(run.measurements, scenario, run.x0_estimate, clutter={"x": 0.1})
