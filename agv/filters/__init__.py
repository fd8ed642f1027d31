"""The estimators: extended and unscented Kalman filters, and their RTS smoothers.

Each is a function of (measurements, scenario, initial mean, options) that returns a
result object (:mod:`agv.filters.result`); the same call filters one run or a batch of
runs of one scenario. :mod:`agv.filters.extended` and :mod:`agv.filters.unscented` hold
the two filters, each a loop over the events of two named steps, ``predict`` and
``update``; :mod:`agv.filters.smoother` the smoothers. What they share:
:mod:`~agv.filters.options` (their checked options), :mod:`~agv.filters.problem` (the
checked data), :mod:`~agv.filters.timeline` (when they predict and update),
:mod:`~agv.filters.augmented` (the state with the input noise), :mod:`~agv.filters.gaussian`
(the Kalman update), :mod:`~agv.filters.gate` (which samples an update uses),
:mod:`~agv.filters.mixture` (Gaussian sums), :mod:`~agv.filters.reduction` (keeping them
small), :mod:`~agv.filters.record` (what a run keeps)
and :mod:`~agv.filters.system` (what they need of a model and of a scenario).
"""

from agv.filters.extended import ekf
from agv.filters.options import EkfOptions, FilterOptions, UkfOptions
from agv.filters.presets import CLUTTER, COMPONENTS, GATE, PLAIN, REPORT, ROBUST
from agv.filters.result import Events, FilterResult, SmootherResult
from agv.filters.smoother import rts, urts
from agv.filters.system import SLIPS, AgvSystem, FilterScenario, LinearSystem, System
from agv.filters.timeline import TIMINGS, build_timeline
from agv.filters.unscented import ukf

__all__ = [
    "CLUTTER",
    "COMPONENTS",
    "GATE",
    "PLAIN",
    "REPORT",
    "ROBUST",
    "SLIPS",
    "TIMINGS",
    "AgvSystem",
    "EkfOptions",
    "Events",
    "FilterOptions",
    "FilterResult",
    "FilterScenario",
    "LinearSystem",
    "SmootherResult",
    "System",
    "UkfOptions",
    "build_timeline",
    "ekf",
    "rts",
    "ukf",
    "urts",
]
