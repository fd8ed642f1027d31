"""State estimation for an autonomous forklift (AGV): model, simulation and filters.

Every module is reachable as an attribute (``agv.model``, ``agv.symbolic``, ...); they are
imported on first use, so that ``import agv`` stays fast and sympy is loaded only when the
model is first needed. The everyday names are re-exported here.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_MODULES = (
    "aisle",
    "batch_means",
    "bound",
    "codegen",
    "conditioning",
    "evaluation",
    "export",
    "factor_graph",
    "faults",
    "filters",
    "learning",
    "measurements",
    "metrics",
    "model",
    "montecarlo",
    "motion",
    "observability",
    "params",
    "plaza",
    "plotting",
    "robustness",
    "scenario",
    "simulation",
    "statistics",
    "studies",
    "symbolic",
    "unicycle",
    "unscented",
    "van_trees",
    "variations",
)
_NAMES = {
    "VehicleParams": "params",
    "Measurements": "measurements",
    "Scenario": "scenario",
    "Sensor": "scenario",
    "case_study": "scenario",
    "validation_cases": "scenario",
    "ekf": "filters",
    "rts": "filters",
    "ukf": "filters",
    "urts": "filters",
    "Run": "simulation",
    "Batch": "simulation",
    "simulate": "simulation",
    "simulate_batch": "simulation",
    "simulate_many": "simulation",
}

__all__ = [*_MODULES, *_NAMES]


def __getattr__(name: str) -> Any:
    if name in _MODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _NAMES:
        return getattr(importlib.import_module(f"{__name__}.{_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
