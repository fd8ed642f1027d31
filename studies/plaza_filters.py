"""The real-vehicle chapter's filter runs: before and after learning, on both Plaza runs.

Run ``i`` is the filter of :data:`CASES` ``[i]`` on its Plaza run, summarised against the
ground truth by :func:`agv.plaza.summary`, with its final estimate and standard
deviations (padded with NaN to the largest state, :data:`STATES`). The noise levels and
range calibrations are the stored ``plaza_fits`` study's (computed first), or, for the
first try, guessed ones. Nothing is random: the seed is unused. The filters are
deterministic, but a Gaussian sum's gate makes discrete choices, so the check run is one
with one Gaussian and no gate; ``rtol`` 1e-7 covers another machine's round-off carried
along a run of thousands of steps.
"""

from pathlib import Path

import numpy as np

from agv import filters, plaza, studies
from agv.unicycle import UnicycleRanges

#: The first try's noise levels, guessed: a range good to half a metre, odometry speed
#: and turn rate, averaged over a second, good to a few centimetres per second and about
#: half a degree per second.
GUESS = {"range_std": 0.5, "speed_density": 1e-3, "turn_density": 1e-4}
#: Per case: its label, the Plaza run, the noise and range calibration (a run of
#: plaza_fits; "guess": the guessed noise and the raw ranges; "hand": the guessed noise
#: and a range bias set by hand, HAND_BIAS), the calibration states
#: (range, turn rate) and the filter ("default": the book's Gaussian sum with its gate;
#: "plain": one Gaussian, no gate).
CASES = (
    ("first try", "Plaza2", "guess", ("none", "none"), "default"),
    ("one bias", "Plaza1", 3, ("none", "bias and scale"), "plain"),
    ("no turn-rate states", "Plaza2", 0, ("none", "none"), "default"),
    ("no turn-rate states", "Plaza2", 0, ("none", "none"), "plain"),
    ("learnt", "Plaza1", 0, ("none", "bias and scale"), "default"),
    ("learnt", "Plaza2", 0, ("none", "bias and scale"), "default"),
    ("Plaza2's own fit", "Plaza2", 2, ("none", "bias and scale"), "plain"),
    ("scale as a state", "Plaza1", 0, ("scale", "bias and scale"), "plain"),
    ("scale as a state", "Plaza2", 0, ("scale", "bias and scale"), "plain"),
    ("biases as states", "Plaza2", 0, ("biases", "bias and scale"), "plain"),
    ("hand-set bias", "Plaza2", "hand", ("none", "none"), "plain"),
)
#: The hand-set case's range bias, m, common to every beacon: about the ranges' median
#: excess over the ground truth's distances, a value a first look at the data suggests.
HAND_BIAS = 2.8
#: The largest state: the pose, four range biases and the turn rate's bias and scale.
STATES = 9

META = {
    "description": "the EKF on both Plaza runs, before and after learning, against the "
    "ground truth (chapter 12)",
    "runs": len(CASES),
    "seed": 0,
    "chunk": len(CASES),
    "check_runs": [3],
    "rtol": 1e-7,
    "cases": [list(case[:3]) + list(case[3]) + [case[4]] for case in CASES],
    "guess": GUESS,
    "hand_bias": HAND_BIAS,
    "fits": "plaza_fits",
}


def compute(run_indices):
    folder = Path(__file__).resolve().parent
    fits = studies.load("plaza_fits", folder)
    stored_fit = studies.load_script("plaza_fits", folder).stored_fit
    runs = {name: plaza.load(name) for name in plaza.RUNS}
    rows = []
    for index in run_indices:
        _, name, source, (ranges, turns), chosen = CASES[index]
        run = runs[name]
        if source in ("guess", "hand"):
            bias = HAND_BIAS if source == "hand" else 0.0
            noise = plaza.Noise(**GUESS)
            system = UnicycleRanges(run.beacons, 1.0, dict.fromkeys(run.beacons, bias))
        else:
            fit = stored_fit(fits, source)
            noise = fit.noise
            if ranges == "none":  # the fit's range calibration, as known numbers
                system = fit.system(run.beacons, turn_calibration=turns)
            else:  # the range calibration as states, from their priors
                system = UnicycleRanges(
                    run.beacons, range_calibration=ranges, turn_calibration=turns
                )
        options = filters.PLAIN if chosen == "plain" else {}
        result = filters.ekf(
            plaza.measurements(run),
            plaza.scenario(run, system, noise),
            plaza.initial_estimate(run, system),
            system=system,
            **options,
        )
        found = np.full((2, STATES), np.nan)
        found[0, : system.state_size] = result.x[-1]
        found[1, : system.state_size] = np.sqrt(np.diag(result.P[-1]))
        rows.append((plaza.summary(run, result), found))
    arrays = {
        key: np.array([summary[key] for summary, _ in rows])
        for key in ("rmse", "heading_rmse", "largest", "nees", "nis", "rejected")
    }
    arrays["final_mean"] = np.array([found[0] for _, found in rows])
    arrays["final_std"] = np.array([found[1] for _, found in rows])
    return arrays
