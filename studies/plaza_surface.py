"""The real-vehicle chapter's likelihood surface: Plaza1's ranges over a scale and a bias.

Run ``i`` is the EKF's log-likelihood of Plaza1's ranges (one Gaussian, no gate, the
turn-rate calibration as states) at the range scale ``SCALES[i]`` for every common range
bias of :data:`BIASES`, at the noise levels of the scale model's fit (run 0 of the stored
``plaza_fits`` study, which must be computed first). A common bias ``c`` is the same as
ranges ``z - c`` with no bias, so the biases of one scale are one batch of the filter.
Nothing is random: the seed is unused. The filter is deterministic; ``rtol`` 1e-9 covers
another machine's round-off in a sum of a few thousand terms.
"""

from pathlib import Path

import numpy as np

from agv import filters, plaza, studies
from agv.measurements import Measurements
from agv.unicycle import UnicycleRanges

#: The grid: range scales, and biases common to every beacon, m.
SCALES = np.round(np.linspace(1.0, 1.1, 21), 6)
BIASES = np.round(np.linspace(-1.0, 3.0, 17), 6)

META = {
    "description": "the EKF's log-likelihood of Plaza1's ranges over a range scale and a "
    "common range bias, at the scale model's fitted noise (chapter 12)",
    "runs": SCALES.size,
    "seed": 0,
    "chunk": 3,
    "check_runs": [10],
    "biases": BIASES.tolist(),
    "fits": "plaza_fits, run 0",
}


def compute(run_indices):
    folder = Path(__file__).resolve().parent
    best = studies.load_script("plaza_fits", folder).stored_fit(
        studies.load("plaza_fits", folder), 0
    )
    run = plaza.load("Plaza1")
    shifted = run.range_values[None] - BIASES[:, None]
    batch = Measurements(run.range_times, run.range_sensors, shifted)
    values = []
    for scale in SCALES[list(run_indices)]:
        system = UnicycleRanges(run.beacons, float(scale), turn_calibration=best.turn_calibration)
        start = np.broadcast_to(
            plaza.initial_estimate(run, system), (BIASES.size, system.state_size)
        )
        result = filters.ekf(
            batch,
            plaza.scenario(run, system, best.noise),
            start,
            system=system,
            store="grid",
            **filters.PLAIN,
        )
        values.append(result.events.log_likelihood.sum(axis=-1))
    return {"scale": SCALES[list(run_indices)], "log_likelihood": np.array(values)}
