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
#: What it was measured to do is in ``studies/robust_default.py`` and chapter 11.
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
