"""Chapter 11's Monte Carlo: five filters on clean and spoiled data of 200 case-study runs.

Run ``i`` is the case study with seed ``i`` (``agv.simulate_batch(scenario, [i])``'s run,
the chapter's seeds 0 to 199). Its measurements are spoiled as the chapter says, each run
from streams of its own (``agv.faults``): the outliers from ``SeedSequence(1,
spawn_key=(i,))``, the drop-outs from ``SeedSequence(2, spawn_key=(i,))``, the children
that ``numpy.random.default_rng(1)`` and ``default_rng(2)`` give run ``i`` of any batch.
The four cases (clean data, outliers, missing samples, a wrong start) and the filters run
on each are ``CASES``; every (case, filter) pair is one of the ``PAIRS`` below, in order.

A stored row is a block of ``BLOCK`` runs (block ``b`` holds runs ``BLOCK b`` to ``BLOCK
b + BLOCK - 1``), computed in one call. Per run (arrays of shape (blocks, BLOCK, pairs,
...)) the study keeps what the chapter's tables and prose read:

``late_sse`` (..., 6), ``after_sse`` (..., 6)
    Sums of the squared errors (estimate minus truth, angles wrapped) over the grid times
    after 10 s and from 20 s on.
``late_max_x``
    The largest ``|e_x|`` after 10 s, m.
``settle_theta``
    When the heading's error enters the encoder's sigma for good, s (NaN: never;
    ``agv.metrics.settling_time``).
``outage_nees`` (..., 2)
    Sums of ``e^2 / P`` of ``x`` and ``y`` over the grid times of the outage.
``nan_times``, ``not_pd_times``
    Grid times with a NaN, or with a covariance not positive definite (``agv.metrics``).
``rejected``, ``rejected_spoiled``, ``rejected_early``
    Samples the gate rejected: all of them, those the case's fault changed, and those
    before 5 s.

and per run and case, ``spoiled`` and ``present`` (blocks, BLOCK, cases): the samples the
fault changed, and those not missing. Per block, for the figures (float32):

``squared_error_sum`` (blocks, series, K + 1, 3)
    The sum over the block's runs of the squared errors of ``x``, ``y`` and ``theta``,
    for the ``SERIES`` pairs;
``variance_sum`` (blocks, 2, K + 1, 2)
    the sum of the variances of ``x`` and ``y``, for the EKF on clean data and with the
    missing samples;
``theta_within`` (blocks, 4, K + 1)
    how many runs have the heading within the encoder's sigma, for the four filters of
    the wrong start.

The test recomputes block 0 (40 runs, about 20 s CPU) in the same single call as the
study made, so on this machine it is the same computation, bit for bit. ``rtol`` 1e-6
with ``atol`` 1e-9 leaves room for another machine's rounding of ``exp`` and ``sin``
carried through 600 filter steps (and for a float32 value that rounds the other way, at
most 1.2e-7 of it); a change of a setting or of the filters' code moves these numbers by
far more. A count or a settling time could move by one on another machine where a
sample sits on the gate's edge or an error on the tolerance's; none did here.
"""

import numpy as np

import agv
from agv import faults, metrics, robustness
from agv.montecarlo import Configuration

BLOCK = 40  # runs per stored row
OURS = {"method": "rk4", "timing": "exact", "variant": "derived"}
FILTERS = {
    "GS-EKF": Configuration("ekf", {**OURS, "components": 9, "gate": 0.999}),
    "GS-UKF": Configuration("ukf", {**OURS, "components": 9, "gate": 0.999}),
    "EKF": Configuration("ekf", {**OURS, "components": 1, "gate": None}),
    "UKF": Configuration("ukf", {**OURS, "components": 1, "gate": None}),
    "EKF, gated": Configuration("ekf", {**OURS, "components": 1, "gate": 0.999}),
}
EVERY = ["GS-EKF", "GS-UKF", "EKF", "UKF", "EKF, gated"]
CASES = {  # the filters run on each case
    "clean": EVERY,
    "outliers": EVERY,
    "missing": ["EKF", "UKF"],
    "wrong start": ["GS-EKF", "EKF", "UKF", "EKF, gated"],
}
PAIRS = [(case, name) for case, names in CASES.items() for name in names]
FIGURED = ["EKF", "UKF", "GS-EKF", "GS-UKF"]  # the filters of the outlier figure
SERIES = [(case, name) for case in ("clean", "outliers") for name in FIGURED]
SERIES += [("missing", "EKF")]
VARIANCES = [("clean", "EKF"), ("missing", "EKF")]
LIDAR = ("x", "d_a")
FAULTS = {
    "outlier_seed": 1,
    "outlier_fraction": 0.03,
    "offset": [1.0, 5.0],
    "dropout_seed": 2,
    "dropout_fraction": 0.10,
    "outage": [12.0, 14.0],
    "wrong_start_sigmas": 5.0,
}
LATE, AFTER, EARLY = 10.0, 20.0, 5.0  # s: after the transient; after the outage; before 5 s

META = {
    "description": "Chapter 11: five filters on clean and spoiled data (outliers, missing "
    "samples, a wrong start) of 200 case-study runs, in blocks of 40 runs",
    "runs": 5,
    "seed": 0,
    "chunk": 1,
    "check_runs": [0],
    "rtol": 1e-6,
    "atol": 1e-9,
    "block": BLOCK,
    "scenario": "case study",
    "truth_seeds": "run i has seed i",
    "faults": FAULTS,
    "lidar": list(LIDAR),
    "configurations": {
        name: {"filter": c.filter, "settings": dict(c.settings), "smooth": c.smooth}
        for name, c in FILTERS.items()
    },
    "cases": CASES,
    "pairs": [list(pair) for pair in PAIRS],
    "series": [list(pair) for pair in SERIES],
    "variances": [list(pair) for pair in VARIANCES],
    "late": LATE,
    "after": AFTER,
    "early": EARLY,
}


def streams(seed, runs):
    """Run ``i``'s generator for a fault seeded by ``seed``: ``default_rng(seed)``'s child
    ``i``."""
    return [np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,))) for i in runs]


def spoil(batch, runs):
    """The four cases' (measurements, initial means) for these runs of a batch."""
    clean = batch.measurements
    dropped = faults.dropouts(
        clean, streams(FAULTS["dropout_seed"], runs), fraction=FAULTS["dropout_fraction"]
    )
    outliers = faults.outliers(
        clean,
        streams(FAULTS["outlier_seed"], runs),
        sensors=LIDAR,
        fraction=FAULTS["outlier_fraction"],
        offset=tuple(FAULTS["offset"]),
    )
    start, end = FAULTS["outage"]
    missing = faults.outage(dropped, sensors=LIDAR, start=start, end=end)
    theta_sigma = np.sqrt(batch.scenario.P0[2, 2])
    wrong_x0 = batch.x0_estimate + FAULTS["wrong_start_sigmas"] * theta_sigma * np.eye(6)[2]
    return {
        "clean": (clean, None),
        "outliers": (outliers, None),
        "missing": (missing, None),
        "wrong start": (clean, wrong_x0),
    }


def compute(run_indices):
    """The blocks ``run_indices``: simulate their runs, spoil them, filter every case."""
    scenario = agv.case_study()
    runs = [BLOCK * block + i for block in run_indices for i in range(BLOCK)]
    batch = agv.simulate_batch(scenario, runs, progress=False)
    cases = spoil(batch, runs)
    outcomes = robustness.filter_cases(
        batch, {case: (*cases[case], names) for case, names in CASES.items()}, FILTERS
    )
    t = batch.t
    late, after, early = t > LATE, t >= AFTER, batch.measurements.times < EARLY
    during = (t >= FAULTS["outage"][0]) & (t < FAULTS["outage"][1])
    tolerance = np.full(6, np.inf)
    tolerance[2] = np.sqrt(scenario.sensor("psi").variance)
    changed = {case: faults.changed(batch.measurements, cases[case][0]) for case in CASES}
    per_run = {key: [] for key in ("late_sse", "after_sse", "late_max_x", "settle_theta")}
    per_run |= {key: [] for key in ("outage_nees", "nan_times", "not_pd_times", "rejected")}
    per_run |= {"rejected_spoiled": [], "rejected_early": []}
    for case, name in PAIRS:
        outcome = outcomes[case][name]
        errors, rejected = outcome.errors, outcome.rejected
        per_run["late_sse"].append(np.sum(errors[:, late] ** 2, axis=1))
        per_run["after_sse"].append(np.sum(errors[:, after] ** 2, axis=1))
        per_run["late_max_x"].append(np.abs(errors[:, late, 0]).max(axis=1))
        settle = metrics.settling_time(t, errors, tolerance)[:, 2]
        per_run["settle_theta"].append(settle)
        normalised = errors[:, during, :2] ** 2 / outcome.variances[:, during, :2]
        per_run["outage_nees"].append(normalised.sum(axis=1))
        per_run["nan_times"].append(outcome.failures.nan)
        per_run["not_pd_times"].append(outcome.failures.not_positive_definite)
        per_run["rejected"].append(rejected.sum(axis=1))
        per_run["rejected_spoiled"].append((rejected & changed[case]).sum(axis=1))
        per_run["rejected_early"].append(rejected[:, early].sum(axis=1))
    blocks, shape = len(run_indices), (len(run_indices), BLOCK)
    counts = {"nan_times", "not_pd_times", "rejected", "rejected_spoiled", "rejected_early"}
    kinds = {key: np.int32 for key in counts} | {"settle_theta": np.float64}  # grid times
    stored = {
        key: np.stack(values, axis=1)
        .astype(kinds.get(key, np.float32))
        .reshape(*shape, len(PAIRS), *np.shape(values[0])[1:])
        for key, values in per_run.items()
    }
    stored["spoiled"] = np.stack([changed[case].sum(axis=1) for case in CASES], axis=1)
    present = [~np.isnan(cases[case][0].values) for case in CASES]
    stored["present"] = np.stack([p.sum(axis=1) for p in present], axis=1)
    for key in ("spoiled", "present"):
        stored[key] = stored[key].astype(np.int32).reshape(*shape, len(CASES))

    def block_sum(values):  # (runs, ...) -> (blocks, ...): the sum over each block's runs
        return values.reshape(blocks, BLOCK, *values.shape[1:]).sum(axis=1)

    stored["squared_error_sum"] = np.stack(
        [block_sum(outcomes[c][n].errors[..., :3] ** 2) for c, n in SERIES], axis=1
    ).astype(np.float32)
    stored["variance_sum"] = np.stack(
        [block_sum(outcomes[c][n].variances[..., :2]) for c, n in VARIANCES], axis=1
    ).astype(np.float32)
    within = [
        np.abs(outcomes["wrong start"][name].errors[..., 2]) <= tolerance[2]
        for name in CASES["wrong start"]
    ]
    stored["theta_within"] = np.stack([block_sum(w) for w in within], axis=1).astype(np.uint8)
    return stored
