"""The filters' default settings and the named configurations the book compares.

The defaults of :func:`agv.filters.ekf` and :func:`agv.filters.ukf` are the configuration
the Monte Carlo chapter recommends: the prior split into a Gaussian sum along the heading
(the case study starts where the heading is seen only to second order, and a single
Gaussian filter is over-confident for its first seconds), and a chi-square gate on each
sample, which is safe once the filter is honest about its error. The other configurations
are one argument away, as keyword sets:

    agv.filters.ekf(measurements, scenario, x0, **agv.filters.PLAIN)   # one Gaussian, no gate
    agv.filters.ekf(measurements, scenario, x0, **agv.filters.REPORT)  # the report's
"""

from __future__ import annotations

from types import MappingProxyType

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
