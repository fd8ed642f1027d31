"""Chapter 11's configuration that cannot lock itself out, through every fault, on two
ensembles: ``agv.filters.ROBUST`` beside the Gaussian sum of nine with its mixture gate
(the package's default) and the plain EKF.

Run ``i`` of an ensemble is the case study with seed ``i``, its truth drawn from the prior
``N(x0, P0)`` (the *prior* ensemble, the estimate starting at ``x0``) or starting at the
origin with the estimate drawn (the *fixed* ensemble, the report's); its measurements are
spoiled from streams of its own (``agv.faults``): 3 % of the lidar's samples off by 1 to
5 m from ``SeedSequence(4, spawn_key=(i,))``, 10 % from ``SeedSequence(11,
spawn_key=(i,))``; the lidar silent from 12 s to 14 s; the heading's start moved by +5,
-5, +10 or -10 of its prior standard deviations (P0 unchanged). ``CASES`` are these eight,
``FILTERS`` the three filters, each run on every case.

A stored row is a block of ``BLOCK`` runs of both ensembles (block ``b`` holds runs
``BLOCK b`` to ``BLOCK b + BLOCK - 1``), computed in one call. Per run (arrays of shape
(blocks, BLOCK, ensembles, cases, filters, ...)):

``late_sse`` (..., 6)
    Sums of the squared errors (angles wrapped) over the grid times after 10 s.
``late_position``, ``return_position``
    The largest position error after 10 s, and from 16 s on (2 s after the lidar's
    return), m.
``settle_theta``
    When the heading's error enters the encoder's sigma for good, s (NaN: never).
``nees_late``
    The mean NEES over the grid times from 5 s on.
``nan_times``, ``not_pd_times``, ``rejected``
    Grid times with a NaN or a covariance not positive definite, and samples rejected.

and, for the robust configuration on clean data, ``window_ratio`` (blocks, BLOCK,
ensembles, windows, 6): each state's mean ``e^2 / P`` over the 1 s windows from 3 s.

The test recomputes block 0 (``BLOCK`` runs of each ensemble, about a minute of CPU) in
the same single call as the study made, so on this machine it is the same computation, bit
for bit; ``rtol`` 1e-6 and ``atol`` 1e-9 leave room for another machine's rounding carried
through 600 filter steps, as in ``studies/bad_data.py``.
"""

import numpy as np

import agv
from agv import faults, metrics, robustness, statistics
from agv.montecarlo import Configuration

BLOCK = 5  # runs of each ensemble per stored row
OURS = {"method": "rk4", "timing": "exact", "variant": "derived"}
FILTERS = {
    "robust": Configuration("ekf", {**OURS, **agv.filters.ROBUST}),
    "default": Configuration("ekf", {**OURS, "components": 9, "gate": 0.999}),
    "EKF": Configuration("ekf", {**OURS, **agv.filters.PLAIN}),
}
ENSEMBLES = ("prior", "fixed")
LIDAR = ("x", "d_a")
OUTLIERS = {"outliers 3 %": (4, 0.03), "outliers 10 %": (11, 0.10)}  # seed, fraction
OFFSET = (1.0, 5.0)  # m
OUTAGE = (12.0, 14.0)  # s
WRONG = {"heading +5": 5.0, "heading -5": -5.0, "heading +10": 10.0, "heading -10": -10.0}
CASES = ["clean", *OUTLIERS, "outage", *WRONG]
LATE, RETURN, NEES_FROM = 10.0, 16.0, 5.0  # s
WINDOWS = {"start": 3.0, "width": 1.0}

META = {
    "description": "Chapter 11: the configuration that cannot lock itself out, the default "
    "and the plain EKF through eight faults, 200 runs of each of two ensembles (truths "
    "from the prior, truths at the origin), in blocks of 5 runs",
    "runs": 40,
    "seed": 0,
    "chunk": 1,
    "check_runs": [0],
    "rtol": 1e-6,
    "atol": 1e-9,
    "block": BLOCK,
    "scenario": "case study",
    "truth_seeds": "run i has seed i, in both ensembles",
    "ensembles": list(ENSEMBLES),
    "cases": CASES,
    "filters": list(FILTERS),
    "configurations": {
        name: {
            "filter": c.filter,
            "settings": {k: dict(v) if k == "clutter" else v for k, v in c.settings.items()},
        }
        for name, c in FILTERS.items()
    },
    "faults": {
        "outliers": {case: list(value) for case, value in OUTLIERS.items()},
        "offset": list(OFFSET),
        "outage": list(OUTAGE),
        "wrong_start_sigmas": WRONG,
        "lidar": list(LIDAR),
    },
    "late": LATE,
    "return": RETURN,
    "nees_from": NEES_FROM,
    "windows": WINDOWS,
}


def streams(seed, runs):
    """Run ``i``'s generator for a fault seeded by ``seed``."""
    return [np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,))) for i in runs]


def spoil(batch, runs):
    """The eight cases' (measurements, initial means) for these runs of a batch."""
    clean = batch.measurements
    cases = {"clean": (clean, None)}
    for case, (seed, fraction) in OUTLIERS.items():
        spoiled = faults.outliers(
            clean, streams(seed, runs), sensors=LIDAR, fraction=fraction, offset=OFFSET
        )
        cases[case] = (spoiled, None)
    cases["outage"] = (faults.outage(clean, sensors=LIDAR, start=OUTAGE[0], end=OUTAGE[1]), None)
    theta_sigma = np.sqrt(batch.scenario.P0[2, 2])
    for case, sigmas in WRONG.items():
        cases[case] = (clean, batch.x0_estimate + sigmas * theta_sigma * np.eye(6)[2])
    return cases


def summarise(outcome, t, tolerance):
    """One (case, filter)'s per-run summaries."""
    errors = outcome.errors
    late, back, settled = t > LATE, t >= RETURN, t >= NEES_FROM
    position = np.hypot(errors[..., 0], errors[..., 1])
    return {
        "late_sse": np.sum(errors[:, late] ** 2, axis=1),
        "late_position": position[:, late].max(axis=1),
        "return_position": position[:, back].max(axis=1),
        "settle_theta": metrics.settling_time(t, errors, tolerance)[:, 2],
        "nees_late": outcome.nees[:, settled].mean(axis=1),
        "nan_times": outcome.failures.nan,
        "not_pd_times": outcome.failures.not_positive_definite,
        "rejected": outcome.rejected.sum(axis=1),
    }


def compute(run_indices):
    """The blocks ``run_indices``: simulate their runs in both ensembles, spoil them,
    filter every case with every filter."""
    scenario = agv.case_study()
    runs = [BLOCK * block + i for block in run_indices for i in range(BLOCK)]
    tolerance = np.full(6, np.inf)
    tolerance[2] = np.sqrt(scenario.sensor("psi").variance)
    per_run, windows = {}, []
    for start in ENSEMBLES:
        batch = agv.simulate_batch(scenario, runs, start=start, progress=False)
        cases = spoil(batch, runs)
        outcomes = robustness.filter_cases(
            batch, {case: (*cases[case], list(FILTERS)) for case in CASES}, FILTERS
        )
        for case in CASES:
            for name in FILTERS:
                for key, value in summarise(outcomes[case][name], batch.t, tolerance).items():
                    per_run.setdefault(key, []).append(value)
        clean = outcomes["clean"]["robust"]
        ratio = clean.errors**2 / clean.variances
        windows.append(statistics.window_means(ratio, batch.t, **WINDOWS)[1])
    counts = {"nan_times", "not_pd_times", "rejected"}
    shape = (len(run_indices), BLOCK, len(ENSEMBLES), len(CASES), len(FILTERS))
    stored = {}
    for key, values in per_run.items():
        kind = np.int32 if key in counts else np.float64 if key == "settle_theta" else np.float32
        array = np.stack(values, axis=1).astype(kind)  # (runs, ensembles x cases x filters, ...)
        stored[key] = array.reshape(*shape, *array.shape[2:])
    window_ratio = np.stack(windows, axis=1).astype(np.float32)
    stored["window_ratio"] = window_ratio.reshape(len(run_indices), BLOCK, *window_ratio.shape[1:])
    return stored
