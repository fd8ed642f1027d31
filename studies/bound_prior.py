"""Chapter 10's Monte Carlo on truths drawn from the prior: four filters over 500 runs.

The chapter compares these filters' RMSE with the Van Trees bound of the same truths
(``studies/van_trees_prior.py``). It computes the truths itself (a few seconds); the
filters' runs are what this study stores, reduced to what the chapter reads:

``squared_error_sum`` (blocks, filters, K + 1, 6)
    Each block's sum over its runs of the squared errors (estimate minus truth, angles
    wrapped): the MSE over the 500 runs is their sum over the blocks over 500.
``final_error`` (blocks, BLOCK, filters, 6)
    Each run's error at the last grid time.
``last_off_time`` (blocks, BLOCK, filters)
    Each run's last grid time with an error above 0.1 m on x or y, s (NaN: never).
``y_sign`` (blocks, BLOCK, 2, K + 1)
    The sign (-1, 0 or 1, int8) of each run's estimate of y by the EKF and the GS9-EKF at
    every grid time: the chapter counts the runs with the wrong sign.
``y_drawn`` (blocks, BLOCK, 2, len(DRAWN))
    Their estimates of y at the times ``DRAWN``, m, which the chapter draws run by run.

A stored row is a block of ``BLOCK`` Monte Carlo runs: block ``b`` holds runs
``BLOCK b`` to ``BLOCK b + BLOCK - 1``, and run ``i`` is
``agv.montecarlo.monte_carlo(scenario, ..., 500, 12, start="prior")``'s run ``i`` (seed
``SeedSequence(12, spawn_key=(i,))``). All ten blocks are computed in one call, so the
500 truths are integrated as one batch, as the chapter's Monte Carlo did before it was
stored. The test recomputes block 0 alone (about 15 s CPU): its 50 truths, integrated
without the other 450, share other steps of the integrator (tolerances 1e-9). Measured,
that moves the squared-error sums by at most 3e-11 of their value and the final errors by
at most 1e-13 m (3e-9 of those above 1e-6 m); ``rtol`` 1e-6 with ``atol`` 1e-9 leaves room
for another machine's rounding, carried through 900 filter steps, while a change of a
setting or of the filters' code moves them by far more. The signs are compared exactly:
measured, every estimate of y in block 0 recomputed alone agrees with the whole batch's to
6e-8 of its own size (the float32 rounding of the copy it was compared with), the
estimates nearest 0 (about 1e-12 m, in the first grid steps) included, so that a sign
would take a change of the order of the estimate itself to flip.
"""

import numpy as np

import agv
from agv import filters, montecarlo
from agv.studies import run_seeds

BLOCK = 50  # Monte Carlo runs per stored row
EXACT = {"method": "rk4", "timing": "exact", "variant": "derived"}
UNSCENTED = {"alpha": 1.0, "beta": 2.0, "kappa": 0.0}
CONFIGURATIONS = {
    "EKF": montecarlo.Configuration("ekf", {**EXACT, **filters.PLAIN, "iterations": 1}),
    "report EKF": montecarlo.Configuration("ekf", {**filters.REPORT, "iterations": 1}),
    "UKF": montecarlo.Configuration("ukf", {**EXACT, **filters.PLAIN, **UNSCENTED}),
    "GS9-EKF": montecarlo.Configuration(
        "ekf", {**EXACT, "components": 9, "gate": 0.999, "iterations": 1}
    ),
}
ESTIMATES = ("EKF", "GS9-EKF")  # whose estimates of y are stored
DRAWN = (1.0, 4.0, 10.0)  # s: when the chapter draws every run's estimate of y
OFF = 0.1  # m: a run is off while its error on x or y is above this

META = {
    "description": "Chapter 10: EKF, report's EKF, UKF and GS9-EKF over 500 case-study runs "
    "whose truths are drawn from the prior, in blocks of 50 runs",
    "runs": 10,
    "seed": 12,
    "chunk": 10,
    "check_runs": [0],
    "rtol": 1e-6,
    "atol": 1e-9,
    "block": BLOCK,
    "scenario": "case study",
    "start": "prior",
    "configurations": {
        name: {"filter": c.filter, "settings": dict(c.settings), "smooth": c.smooth}
        for name, c in CONFIGURATIONS.items()
    },
    "estimates": list(ESTIMATES),
    "drawn": list(DRAWN),
    "off": OFF,
}


def compute(run_indices):
    """The blocks ``run_indices``: simulate their runs in one batch and filter them."""
    scenario = agv.case_study()
    runs = [BLOCK * block + i for block in run_indices for i in range(BLOCK)]
    batch = agv.simulate_batch(
        scenario, run_seeds(META["seed"], runs), start="prior", progress=False
    )
    outcomes = montecarlo.evaluate(
        CONFIGURATIONS, batch.scenario, batch.measurements, batch.x0_estimate, batch.x
    )
    errors = np.stack([outcomes[name].errors for name in CONFIGURATIONS], axis=1)
    errors = errors.reshape(len(run_indices), BLOCK, *errors.shape[1:])  # (b, B, f, K+1, 6)
    off = np.max(np.abs(errors[..., :2]), axis=-1) > OFF
    last = off.shape[-1] - 1 - np.argmax(off[..., ::-1], axis=-1)
    estimates = np.stack(
        [batch.x[:, :, 1] + outcomes[name].errors[:, :, 1] for name in ESTIMATES], axis=1
    ).reshape(len(run_indices), BLOCK, len(ESTIMATES), -1)  # (b, B, 2, K+1)
    drawn = [int(np.argmin(np.abs(scenario.grid - when))) for when in DRAWN]
    return {
        "squared_error_sum": np.sum(errors**2, axis=1),
        "final_error": errors[..., -1, :],
        "last_off_time": np.where(off.any(axis=-1), scenario.grid[last], np.nan),
        "y_sign": np.sign(estimates).astype(np.int8),
        "y_drawn": estimates[..., drawn],
    }
