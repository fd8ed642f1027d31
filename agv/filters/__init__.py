"""The estimators: extended and unscented Kalman filters, and their RTS smoothers.

Each is a function of (measurements, scenario, initial mean, settings) that returns a
result object (:mod:`agv.filters.result`); the same call filters one run or a batch of
runs of one scenario. :mod:`agv.filters.extended` and :mod:`agv.filters.unscented` hold
the two filters, :mod:`agv.filters.smoother` the smoothers, :mod:`agv.filters.mixture` the
Gaussian sums, :mod:`agv.filters.timeline` when they predict and update, and
:mod:`agv.filters.system` what model they use.
"""

from agv.filters.extended import ekf
from agv.filters.presets import COMPONENTS, GATE, PLAIN, REPORT
from agv.filters.result import Events, FilterResult, SmootherResult
from agv.filters.smoother import rts, urts
from agv.filters.system import SLIPS, AgvSystem, LinearSystem
from agv.filters.timeline import TIMINGS, build_timeline
from agv.filters.unscented import ukf

__all__ = [
    "COMPONENTS",
    "GATE",
    "PLAIN",
    "REPORT",
    "SLIPS",
    "TIMINGS",
    "AgvSystem",
    "Events",
    "FilterResult",
    "LinearSystem",
    "SmootherResult",
    "build_timeline",
    "ekf",
    "rts",
    "ukf",
    "urts",
]
