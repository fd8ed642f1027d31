"""How good an estimator is, gathered under one name.

The evaluation of estimators lives in modules named after what they hold:
:mod:`agv.metrics` (errors against the truth with the angles wrapped, RMSE, NEES, NIS
bands, settling times, failures), :mod:`agv.montecarlo` (estimators evaluated over many
runs), :mod:`agv.bound` (the posterior Cramér-Rao bound) and :mod:`agv.observability`.
This module re-exports their public names, so that ``agv.evaluation.rmse`` and
``agv.metrics.rmse`` are one function; it defines nothing of its own.
"""

from __future__ import annotations

from agv.bound import Bound, posterior_crb
from agv.metrics import (
    Failures,
    chi2_band,
    errors,
    estimation_errors,
    failures,
    nees,
    normalised_errors,
    rmse,
    settling_time,
    wrong_sign_fraction,
)
from agv.model import ANGLE_STATES
from agv.montecarlo import Configuration, MonteCarlo, Outcome, evaluate, monte_carlo
from agv.observability import LocalObservability, local_observability

__all__ = [
    "ANGLE_STATES",
    "Bound",
    "Configuration",
    "Failures",
    "LocalObservability",
    "MonteCarlo",
    "Outcome",
    "chi2_band",
    "errors",
    "estimation_errors",
    "evaluate",
    "failures",
    "local_observability",
    "monte_carlo",
    "nees",
    "normalised_errors",
    "posterior_crb",
    "rmse",
    "settling_time",
    "wrong_sign_fraction",
]
