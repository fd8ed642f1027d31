"""How good an estimator is, gathered under one name.

The evaluation of estimators lives in modules named after what they hold:
:mod:`agv.metrics` (errors against the truth with the angles wrapped, RMSE, NEES, NIS
bands, settling times, failures), :mod:`agv.montecarlo` (estimators evaluated over many
runs), :mod:`agv.van_trees` (the Van Trees bound: no estimator's mean squared error is
below it), :mod:`agv.bound` (the covariance of an EKF linearised at the truth, which is
not a bound) and :mod:`agv.observability`.
This module re-exports their public names, so that ``agv.evaluation.rmse`` and
``agv.metrics.rmse`` are one function; it defines nothing of its own.
"""

from __future__ import annotations

from agv.bound import LinearisedAtTruth, linearised_at_truth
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
from agv.van_trees import VanTreesBound, van_trees_bound

__all__ = [
    "ANGLE_STATES",
    "Configuration",
    "Failures",
    "LinearisedAtTruth",
    "LocalObservability",
    "MonteCarlo",
    "Outcome",
    "VanTreesBound",
    "chi2_band",
    "errors",
    "estimation_errors",
    "evaluate",
    "failures",
    "linearised_at_truth",
    "local_observability",
    "monte_carlo",
    "nees",
    "normalised_errors",
    "rmse",
    "settling_time",
    "van_trees_bound",
    "wrong_sign_fraction",
]
