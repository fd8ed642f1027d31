"""Chapter 9's paired comparison of the EKF and the UKF, run by run, on both ensembles.

The report preferred its UKF because its estimate of ``y`` looked better in the first
seconds of one run. A preference is a paired question: the two filters on the same data,
run by run. This study runs the plain EKF and the plain UKF (one Gaussian, no gate; RK4
steps, exact timing, the derived equations; the report's unscented weights) on 500 runs of
the case study in each of two ensembles and keeps, per run, each state's RMSE over three
windows of the grid: the first 10 s, after 10 s, and the whole run.

``fixed_*`` (runs, 2, 6)
    Truths that start at the case study's initial state, as the report's did. Run ``i``
    has the seed ``SeedSequence(2026, spawn_key=(i,))``: it is chapter 9's run ``i``.
``prior_*`` (runs, 2, 6)
    Truths whose initial state is drawn from the prior ``N(x0, P0)`` that the filters
    start from. Run ``i`` has the seed ``SeedSequence(12, spawn_key=(i,))``: it is chapter
    10's run ``i`` on the prior.

``*`` is ``early`` (grid times up to 10 s), ``late`` (after 10 s) or ``whole``; the second
axis is (EKF, UKF); RMSE in m, rad, rad/s as the state. The two seeds are the two
chapters' own, so that the runs compared here are the runs those chapters show.

``fixed_nees``, ``prior_nees`` (runs, 2)
    Each run's NEES per degree of freedom, NEES / 6, averaged over the grid times from
    ``CONSISTENT_AFTER`` (5 s) on: 1 in expectation for a consistent filter.
``fixed_ratios``, ``prior_ratios`` (runs, 2, 6)
    Each run's ``e_i^2 / P_ii`` per state, averaged over the same times.

The test recomputes runs 0, 250 and 499 alone. A run's truth is integrated with the other
runs of its chunk and shares their steps (``agv.simulation``), at the level of the
integrator's tolerances (1e-9); measured on the neighbouring study ``bound_prior``, that
moves a run's errors by about 1e-13 m. ``rtol`` 1e-6 with ``atol`` 1e-9 leaves room for
another machine's rounding, carried through 900 filter steps, while a change of a setting
or of a filter moves an RMSE by far more.
"""

import numpy as np

import agv
from agv import filters, metrics, montecarlo
from agv.studies import run_seeds

EXACT = {"method": "rk4", "timing": "exact", "variant": "derived", **filters.PLAIN}
UNSCENTED = {"alpha": 1.0, "beta": 2.0, "kappa": 0.0}  # the report's weights
CONFIGURATIONS = {
    "EKF": montecarlo.Configuration("ekf", {**EXACT, "iterations": 1}),
    "UKF": montecarlo.Configuration("ukf", {**EXACT, **UNSCENTED}),
}
SEEDS = {"fixed": 2026, "prior": 12}  # chapter 9's and chapter 10's
EARLY = 10.0  # s: the end of the first window
CONSISTENT_AFTER = 5.0  # s: the consistency is measured from here on, as in chapter 9

META = {
    "description": "Chapter 9: the plain EKF and UKF run by run on 500 runs of each "
    "ensemble (truths fixed at the initial state, truths from the prior), each state's "
    "RMSE over the first 10 s, after 10 s and over the run, and from 5 s on the NEES per "
    "degree of freedom and each state's e^2/P",
    "runs": 500,
    "seed": SEEDS["fixed"],
    "seeds": SEEDS,
    "chunk": 25,
    "rtol": 1e-6,
    "atol": 1e-9,
    "scenario": "case study",
    "early": EARLY,
    "consistent_after": CONSISTENT_AFTER,
    "configurations": {
        name: {"filter": c.filter, "settings": dict(c.settings), "smooth": c.smooth}
        for name, c in CONFIGURATIONS.items()
    },
}


def compute(run_indices):
    """Runs ``run_indices`` of both ensembles: simulate, filter, and keep the RMSEs and
    the normalised errors."""
    scenario = agv.case_study()
    early = scenario.grid <= EARLY
    consistent = scenario.grid >= CONSISTENT_AFTER
    windows = {"early": early, "late": ~early, "whole": np.ones_like(early)}
    arrays = {}
    for start, seed in SEEDS.items():
        batch = agv.simulate_batch(
            scenario, run_seeds(seed, run_indices), start=start, progress=False
        )
        outcomes = montecarlo.evaluate(
            CONFIGURATIONS, batch.scenario, batch.measurements, batch.x0_estimate, batch.x
        )
        errors = np.stack([outcomes[name].errors for name in CONFIGURATIONS], axis=1)
        for window, when in windows.items():
            arrays[f"{start}_{window}"] = metrics.rmse(errors[:, :, when], axis=-2)
        nees = np.stack([outcomes[name].nees for name in CONFIGURATIONS], axis=1)
        arrays[f"{start}_nees"] = nees[:, :, consistent].mean(axis=-1) / errors.shape[-1]
        variances = np.stack([outcomes[name].variances for name in CONFIGURATIONS], axis=1)
        ratios = errors[:, :, consistent] ** 2 / variances[:, :, consistent]
        arrays[f"{start}_ratios"] = ratios.mean(axis=-2)
    return arrays
