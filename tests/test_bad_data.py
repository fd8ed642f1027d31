"""The claims chapter 11 (bad data) makes in words, each checked on runs of its own.

The chapter reads 200 stored runs (``studies/bad_data.py``); these tests filter the first
``RUNS`` seeds again with the study's own faults, filters and cases (imported from the
study's script, so the two cannot drift apart), and check each yes-or-no statement of the
prose with a tolerance that has a reason of its own: the book's target, the chapter's own
definition of a lost run, a binomial bound for a gate's rejections, or the three growth
laws that an outage's drift is compared with.
"""

import numpy as np
import pytest
from scipy import stats

import agv
from agv import faults, metrics, robustness, studies
from agv.montecarlo import Configuration

RUNS = 8  # seeds 0 to 7
#: Each test below that says "some runs are lost" would fail by chance if every one of the
#: RUNS runs settled; at the chapter's measured rates (39 % and 32.5 % of the runs settle
#: for the gated filters, 40 % of 10 for the GS-UKF) that chance is at most 0.4 ** 8 < 1e-3.


@pytest.fixture(scope="module")
def study():
    return studies.load_script("bad_data")


@pytest.fixture(scope="module")
def runs(study):
    """The study's cases on seeds 0 to RUNS - 1, with the exercises' filters added."""
    scenario = agv.case_study()
    batch = agv.simulate_batch(scenario, range(RUNS), progress=False)
    spoiled = study.spoil(batch, range(RUNS))
    filters = dict(study.FILTERS)
    filters["GS-EKF, no gate"] = Configuration("ekf", {**study.OURS, "components": 9, "gate": None})
    names = {case: list(names) for case, names in study.CASES.items()}
    names["missing"] += ["GS-EKF"]  # the exercise on the gate after the outage
    names["wrong start"] += ["GS-UKF", "GS-EKF, no gate"]  # the exercise on the wrong start
    cases = {case: (*spoiled[case], names[case]) for case in names}
    outcomes = robustness.filter_cases(batch, cases, filters)
    return batch, spoiled, outcomes


def _late_rmse(outcome, t):
    return metrics.rmse(outcome.errors[:, t > 10.0], axis=(0, 1))


def _settled(outcome, scenario, t):
    tolerance = np.full(6, np.inf)
    tolerance[2] = np.sqrt(scenario.sensor("psi").variance)  # the encoder's sigma
    return ~np.isnan(metrics.settling_time(t, outcome.errors, tolerance)[:, 2])


def test_no_filter_breaks_on_any_fault(runs):
    """ "The filters survive every fault numerically": no NaN, no covariance that is not
    positive definite, in any run of any filter on any fault."""
    _, _, outcomes = runs
    for case, results in outcomes.items():
        for name, outcome in results.items():
            assert outcome.failures.total == 0, (case, name)


def test_the_gated_defaults_meet_the_target_on_outliers_and_the_ungated_filters_do_not(runs):
    """The book's target: the RMSE after 10 s with the outliers within 1.5 times the clean
    one, on every state. The defaults reject every outlier, so they lose 3 % of the lidar's
    samples and nothing else: their ratio should be near 1/sqrt(0.97) = 1.015 at most, far
    inside 1.5; an ungated filter takes outliers of 1 to 5 m, hundreds of the lidar's sigma
    of centimetres, and misses the target on y by far more than 1.5."""
    batch, spoiled, outcomes = runs
    moved = faults.changed(batch.measurements, spoiled["outliers"][0])
    for name in ("GS-EKF", "GS-UKF"):
        ratio = _late_rmse(outcomes["outliers"][name], batch.t) / _late_rmse(
            outcomes["clean"][name], batch.t
        )
        assert np.all(ratio <= 1.5), (name, ratio)
        assert np.all(outcomes["outliers"][name].rejected[moved]), name
    for name in ("EKF", "UKF"):
        ratio = _late_rmse(outcomes["outliers"][name], batch.t) / _late_rmse(
            outcomes["clean"][name], batch.t
        )
        assert ratio[1] > 1.5, (name, ratio)


def test_on_clean_data_the_default_gate_rejects_what_its_probability_says(runs):
    """The exercise on the gate's price: on clean data a consistent filter's gate rejects
    a good sample with probability 0.001; the GS-EKF's count lies inside the two-sided
    99.9 % interval of a binomial count with that probability (independent rejections)."""
    _, _, outcomes = runs
    rejected = outcomes["clean"]["GS-EKF"].rejected
    low, high = stats.binom.interval(0.999, rejected.size, 0.001)
    assert low <= rejected.sum() <= high, (rejected.sum(), low, high)


def test_on_seed_3_the_gated_gaussian_sum_keeps_its_samples(runs):
    """Seed 3: the single gated EKF is lost (its error of x after 10 s above the chapter's
    10 cm; ``test_filters_agv`` checks its lock-out), the gated Gaussian sum is not."""
    batch, _, outcomes = runs
    late = batch.t > 10.0
    worst = {
        name: np.abs(outcomes["clean"][name].errors[3, late, 0]).max()
        for name in ("EKF, gated", "GS-EKF")
    }
    assert worst["EKF, gated"] > 0.1 and worst["GS-EKF"] < 0.1, worst


def test_from_a_wrong_start_the_ungated_filters_recover_and_the_gated_ones_do_not(runs):
    """ "The filters without a gate recover" (every run settles on the heading); the gated
    ones, the default GS-EKF, the single gated EKF and the GS-UKF, lose runs for good; the
    Gaussian sum without its gate recovers, so the gate is what fails."""
    batch, _, outcomes = runs
    wrong = outcomes["wrong start"]
    settled = {name: _settled(outcome, batch.scenario, batch.t) for name, outcome in wrong.items()}
    for name in ("EKF", "UKF", "GS-EKF, no gate"):
        assert settled[name].all(), (name, settled[name])
    for name in ("GS-EKF", "EKF, gated", "GS-UKF"):
        assert not settled[name].all(), (name, settled[name])


def test_the_gate_lets_the_lidar_back_in_after_the_outage(runs, study):
    """The exercise on the gate after the outage: in the first second after the lidar's
    return the GS-EKF rejects no more of its samples than the upper end of the 99.9 %
    binomial interval at the gate's probability 0.001."""
    _, spoiled, outcomes = runs
    measurements = spoiled["missing"][0]
    end = study.FAULTS["outage"][1]
    back = (
        np.isin(measurements.sensors, study.LIDAR)
        & (measurements.times >= end)
        & (measurements.times < end + 1.0)
    )
    present = ~np.isnan(measurements.values[:, back])
    rejected = outcomes["missing"]["GS-EKF"].rejected[:, back]
    assert rejected.sum() <= stats.binom.interval(0.999, int(present.sum()), 0.001)[1]


def test_the_growth_over_the_outage_is_honest(runs):
    """ "The growth is honest": over the outage the EKF's mean of e^2/P of x and y is 1
    to within four standard errors. A run's mean of e^2/P over the outage has a standard
    deviation of at most 1.5 over the 200 stored runs (measured: 1.45 for x, 1.17 for y),
    so the mean of RUNS runs has one of at most 1.5 / sqrt(RUNS)."""
    batch, _, outcomes = runs
    outcome = outcomes["missing"]["EKF"]
    during = (batch.t >= 12.0) & (batch.t < 14.0)
    normalised = outcome.errors[:, during, :2] ** 2 / outcome.variances[:, during, :2]
    per_state = normalised.mean(axis=(0, 1))
    assert np.all(np.abs(per_state - 1) <= 4 * 1.5 / np.sqrt(RUNS)), per_state


def test_a_longer_outage_drifts_as_an_error_that_stays_what_it_was(runs, study):
    """The exercise on a longer outage: twice the outage adds a standard deviation of x
    closer to twice (an error of speed or heading that stays what it was) than to 2^(1/2)
    (a random walk of the position) or to 2^(3/2) (a random walk of the speed): between
    the geometric midpoints 2^(3/4) and 2^(5/4)."""
    batch, _, _ = runs
    start = study.FAULTS["outage"][0]
    settings = study.FILTERS["EKF"].settings
    sigma = {}
    for length in (2.0, 4.0):
        silent = faults.outage(
            batch.measurements, sensors=study.LIDAR, start=start, end=start + length
        )
        result = agv.ekf(silent, batch.scenario, batch.x0_estimate, store="grid", **settings)
        variance = result.P[..., 0, 0].mean(axis=0)
        sigma[length] = np.sqrt(variance[np.searchsorted(batch.t, start + length - 0.05 - 1e-9)])
        sigma_start = np.sqrt(variance[np.searchsorted(batch.t, start - 1e-9)])
    added = {length: np.sqrt(s**2 - sigma_start**2) for length, s in sigma.items()}
    assert 2**0.75 < added[4.0] / added[2.0] < 2**1.25, added
