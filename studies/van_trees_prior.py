"""Chapter 10's Van Trees bound over 500 truths drawn from the prior, at every grid time.

:func:`agv.van_trees.van_trees_bound` of the chapter's truths,
``agv.simulate_many(agv.case_study(), 500, 12, start="prior")`` (the truths of
``studies/bound_prior.py``'s filters), with the scenario's sensors and with a lidar of half
the noise standard deviation (the variances of ``x`` and ``d_a`` a quarter). It costs
about 45 s of CPU for each set of sensors, most of it the factorisation of the information
of ``(x_0, w_0, ..., w_(k-1))`` (up to 1206 x 1206) at each of the 601 grid times: too
much to execute on every build. What the chapter reads:

``variance`` (K + 1, 6)
    The bound's diagonal over the 500 truths, at each grid time (m^2, rad^2, ...).
``standard_error``, ``bias`` (K + 1, 6)
    Its Monte Carlo standard error and its estimated upward bias
    (``VanTreesBound.standard_error`` and ``.bias``, diagonals), from ``GROUPS`` disjoint
    groups of 50 truths (truth ``i`` in group ``i % GROUPS``), at every
    ``ERROR_EVERY``-th grid time and NaN at the others.
``better_variance``, ``better_standard_error``, ``better_bias``
    The same with the better lidar.

A stored row is a grid time, not a Monte Carlo run: row ``k`` is the bound at
``t_k = 0.05 k`` s, a function of the seed and ``k`` alone (through the 500 truths, always
integrated as one batch). The bound at ``t_k`` depends only on the truths up to ``t_k``,
and :func:`compute` stops at the last row asked for, so the test recomputes rows 0, 10 and
20 (0, 0.5 and 1 s) in a few seconds: the 500 truths, integrated as here, and the bound up
to 1 s. The same operations in the same order give the same numbers on this machine;
``rtol`` 1e-6 leaves room for another machine's rounding in the factorisations, while a
change of the model, the sensors, the timeline or the bound's code moves them by far more.
"""

import dataclasses

import numpy as np

import agv
from agv.van_trees import van_trees_bound

RUNS = 500  # truths from the prior
GROUPS = 10  # disjoint groups of truths for the Monte Carlo error
ERROR_EVERY = 10  # the groups' bounds every 10th grid time (0.5 s)
LIDAR = ("x", "d_a")  # the lidar's sensors, whose variances the better lidar divides by 4

META = {
    "description": "Chapter 10: the Van Trees bound over 500 case-study truths drawn from the "
    "prior, with the scenario's sensors and a lidar of half the noise, one row per grid time",
    "runs": 601,
    "seed": 12,
    "chunk": 601,
    "check_runs": [0, 10, 20],
    "rtol": 1e-6,
    "atol": 0.0,
    "truths": RUNS,
    "groups": GROUPS,
    "error_every": ERROR_EVERY,
    "scenario": "case study",
    "start": "prior",
    "better_lidar": {"sensors": list(LIDAR), "variance_factor": 0.25},
}


def better_lidar(scenario):
    """The scenario's sensors with the lidar's variances divided by 4."""
    return tuple(
        dataclasses.replace(sensor, variance=sensor.variance / 4)
        if sensor.name in LIDAR
        else sensor
        for sensor in scenario.sensors
    )


def compute(run_indices):
    """The bound at the grid times ``run_indices``, with both lidars."""
    scenario = agv.case_study()
    truths = agv.simulate_many(scenario, RUNS, META["seed"], start="prior", progress=False)
    until = float(scenario.grid[max(run_indices)])
    settings = {"groups": GROUPS, "error_every": ERROR_EVERY, "until": until}
    arrays = {}
    for prefix, sensors in (("", None), ("better_", better_lidar(scenario))):
        bound = van_trees_bound(truths, sensors=sensors, **settings)
        for name, value in (
            ("variance", bound.cov),
            ("standard_error", bound.standard_error),
            ("bias", bound.bias),
        ):
            arrays[prefix + name] = np.diagonal(value, axis1=-2, axis2=-1)[run_indices]
    return arrays
