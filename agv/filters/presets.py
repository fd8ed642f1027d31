"""The filters' default settings and the named configurations the book compares.

The defaults of :func:`agv.filters.ekf` and :func:`agv.filters.ukf` are the configuration
the Monte Carlo chapter recommends: the prior split into a Gaussian sum along the heading
(the case study starts where the heading is seen only to second order, and a single
Gaussian filter is over-confident for its first seconds), and a chi-square gate on each
sample, which is safe once the filter is honest about its error. The other configurations
are one argument away, as keyword sets:

    agv.filters.ekf(measurements, scenario, x0, **agv.filters.PLAIN)   # one Gaussian, no gate
    agv.filters.ekf(measurements, scenario, x0, **agv.filters.REPORT)  # the report's
    agv.filters.ekf(measurements, scenario, x0, **agv.filters.ROBUST)  # cannot lock out
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

#: Gaussian-sum components of the prior, by default (see :mod:`agv.filters.mixture`).
COMPONENTS = 9
#: Probability of the innovation gate, by default.
GATE = 0.999
#: One Gaussian and no gate: the textbook EKF and UKF of chapters 5 to 8.
PLAIN = MappingProxyType({"components": 1, "gate": None})
#: The report's configuration: forward-Euler steps, its tick timing, its printed equations,
#: one Gaussian and no gate (its listing's two slips are a separate setting, ``slips``).
REPORT = MappingProxyType(
    {"method": "euler", "timing": "tick", "variant": "report", "components": 1, "gate": None}
)
#: The share of a sensor's samples that :data:`CLUTTER` takes to be outliers.
CLUTTER_RATE = 0.1
#: The span of a reading over which an outlier may land, per unit of the reading (m for
#: the lidar's distances, rad/s for the wheel rate); the heading's is a whole turn.
CLUTTER_SPAN = 10.0
#: What an outlier's reading is taken to be, per sensor, for :data:`ROBUST`: a share
#: ``CLUTTER_RATE`` of the samples, landing anywhere over ``CLUTTER_SPAN`` (or a whole turn
#: of the heading): the density ``CLUTTER_RATE / span``, per unit of the reading.
CLUTTER = MappingProxyType(
    {
        "x": CLUTTER_RATE / CLUTTER_SPAN,
        "d_a": CLUTTER_RATE / CLUTTER_SPAN,
        "psi": CLUTTER_RATE / (2 * np.pi),
        "phi_dot": CLUTTER_RATE / CLUTTER_SPAN,
    }
)
#: A configuration that cannot lock itself out. The prior is split along the heading (9)
#: and along ``y`` (3), 27 components; every component gates its own samples at 0.999,
#: and a sample it rejects weighs it by the clutter density :data:`CLUTTER`; after 7
#: consecutive samples of a sensor outside the gate the sensor is used again until one
#: falls inside; after every grid step components lighter than 1e-9 are dropped and
#: components closer than 0.1 (symmetric Kullback-Leibler divergence) merged.
#:
#: Measured (``studies/robust_default.py``, chapter 11; 200 case-study runs each with truths
#: drawn from the prior and with truths at the origin, EKF): a heading started 5 or 10
#: prior sigmas off settles in 99.5 to 100 % of the runs (the default: 0 to 80 %); 3 % and
#: 10 % of the lidar's samples off by 1 to 5 m raise the RMSE after 10 s by at most 1.016
#: and 1.057 times (largest state); no clean run lost, NEES/n after 5 s 1.03 [0.99, 1.06]
#: (prior) and 0.98 [0.95, 1.01] (origin); no run off 2 s after a 2 s lidar outage; no NaN
#: or covariance not positive definite. Missed: each state's mean e^2/P over 1 s windows
#: from 3 s spans 0.72 to 2.28 (prior; y and theta near 4 s) and 0.44 to 1.22 (origin),
#: against [0.8, 1.25]; a run costs 4.1 times the plain EKF's CPU time, as the default does
#: (``benchmarks/robust_cost.py``). After a start 10 sigmas off, more runs from the prior
#: have their position off by 10 cm after 16 s than with the plain EKF (26 and 7 of 200
#: against 6 and 1).
ROBUST = MappingProxyType(
    {
        "components": 9,
        "lateral_components": 3,
        "gate": 0.999,
        "clutter": CLUTTER,
        "reopen": 7,
        "merge": 0.1,
        "prune": 1e-9,
    }
)
