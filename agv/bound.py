"""The covariance of an EKF linearised at the truth: a reference, not a bound.

This module's recursion runs, along each true trajectory, the Riccati equation of an
extended Kalman filter that knew where to linearise:

    predict  P <- A P A^T (+ blockdiag(0, Q) where a new step's noise enters),
    update   P^-1 <- P^-1 + H^T R^-1 H,

on the same timeline as the exact-timing filter (the noise held over each grid step in
the augmented state, samples at their own times), started from ``P_0``, with the
Jacobians ``A`` and ``H`` evaluated on the *true* trajectory of each run. It is the
covariance form of the recursion of Tichavsky, Muravchik and Nehorai (1998), which needs
no inverse of the singular noise ``D Q D^T`` (Ristic, Arulampalam and Gordon 2004, ch. 4),
but with the expectations taken at the end instead of inside the recursion.

For a linear-Gaussian system it is the Kalman filter's covariance, the exact minimum mean
squared error. For a nonlinear one it is **not a bound**. The marginal information of
``x_k`` is a Schur complement of the joint information, and the Schur complement is
jointly concave: the mean of the runs' informations ``P_k^-1`` is at most the marginal of
their mean joint information, the expectation that Tichavsky's recursion takes inside.
So the inverse of that mean, ``cov`` with ``average="information"``, lies *above* that
recursion's bound, and nothing keeps it below the best achievable error. A scalar example
shows it above the minimum mean squared error (``tests/test_van_trees.py``); the bound
that is a theorem for this model is :func:`agv.van_trees.van_trees_bound`. The covariance
average, ``average="covariance"``, is larger still (the matrix inverse is operator
convex). What the construction describes is how much a filter linearised at the right
place would believe it knows, run by run.

The truths of :class:`Truths` and the sensors of :func:`_with_sensors` are also what the
Van Trees bound takes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from agv.filters.augmented import augmented_prior, augmented_transition, linearised_flow
from agv.filters.gaussian import symmetrize
from agv.filters.system import AgvSystem, System
from agv.filters.timeline import build_timeline
from agv.measurements import Measurements
from agv.model import Method
from agv.scenario import Scenario, Sensor


class Truths(Protocol):
    """What the bound needs of a run or a batch (:class:`agv.simulation.Run`, ``Batch``)."""

    scenario: Scenario
    x: NDArray[np.float64]
    input_noise: NDArray[np.float64]
    measurements: Measurements


@dataclass(frozen=True, eq=False)
class GridCovariance:
    """Covariances on the scenario's grid.

    Attributes
    ----------
    t : numpy.ndarray, shape (K + 1,)
        The grid, s.
    cov : numpy.ndarray, shape (K + 1, n, n)
        A covariance at each grid time.
    """

    t: NDArray[np.float64]
    cov: NDArray[np.float64]

    @property
    def std(self) -> NDArray[np.float64]:
        """Square roots of the diagonal of :attr:`cov`, per state, (K + 1, n)."""
        return np.sqrt(np.diagonal(self.cov, axis1=-2, axis2=-1))


@dataclass(frozen=True, eq=False)
class LinearisedAtTruth(GridCovariance):
    """The covariance of an EKF linearised at the truth, on the scenario's grid (not a
    bound: see the module's docstring).

    Attributes
    ----------
    t : numpy.ndarray, shape (K + 1,)
        The grid, s.
    cov : numpy.ndarray, shape (K + 1, n, n)
        The inverse of the runs' average information (or the runs' average covariance,
        see ``average``).
    runs_cov : numpy.ndarray, shape (R, K + 1, n, n)
        Each run's covariance-form recursion along its own truth.
    average : {"information", "covariance"}
        How the runs were averaged.
    """

    runs_cov: NDArray[np.float64]
    average: str

    def with_average(self, average: Literal["information", "covariance"]) -> LinearisedAtTruth:
        """The same runs averaged the other way (no recursion is run again)."""
        cov = _average(self.runs_cov, average)
        return LinearisedAtTruth(t=self.t, cov=cov, runs_cov=self.runs_cov, average=average)


def linearised_at_truth(
    truths: Truths,
    *,
    P0: NDArray[np.float64] | None = None,
    method: Method = "rk4",
    average: Literal["information", "covariance"] = "information",
    sensors: Sequence[Sensor] | None = None,
    system: System | None = None,
) -> LinearisedAtTruth:
    """The covariance of an EKF linearised at each of ``truths`` (a run or a batch).

    Parameters
    ----------
    truths : Run or Batch
        The true trajectories on the grid (``x``), the noise each step held
        (``input_noise``), and the samples (``measurements``: their times and sensors set
        the timeline; a NaN sample is missing and brings no information).
    P0 : array_like, shape (6, 6), optional
        Initial covariance; the scenario's by default.
    method : {"rk4", "euler"}
        How the Jacobians of each prediction interval are computed.
    average : {"information", "covariance"}
        How the runs are averaged: the inverse of their mean information (the smaller of
        the two), or their mean covariance. Neither is a bound (see the module's
        docstring).
    sensors : sequence of Sensor, optional
        The sensors to assume, with the names and periods of the scenario's but their own
        variances: the same truths with better (or worse) sensors. The scenario's by
        default.
    system : System, optional
        Another model (a :class:`agv.filters.system.LinearSystem` for checks).

    Returns
    -------
    LinearisedAtTruth
    """
    _check_average(average)
    scenario = truths.scenario
    if sensors is not None:
        scenario = _with_sensors(scenario, sensors)
    system = AgvSystem(scenario.params, method) if system is None else system
    n = system.state_size
    truth = np.asarray(truths.x, dtype=float).reshape(-1, *np.shape(truths.x)[-2:])
    runs = truth.shape[0]
    noise = np.asarray(truths.input_noise, dtype=float).reshape(runs, -1, system.noise_size)
    measurements = truths.measurements
    missing = np.isnan(np.asarray(measurements.values).reshape(runs, -1))
    timeline = build_timeline(scenario, measurements, "exact")
    grid = scenario.grid
    P0 = scenario.P0 if P0 is None else np.asarray(P0, dtype=float)
    _, cov = augmented_prior(truth[:, 0], P0, scenario.input_noise_cov)
    state = truth[:, 0]
    grid_cov = np.empty((runs, grid.size, n, n))
    step = 0
    for j, event in enumerate(timeline.events):
        if j:
            # The augmented transition along the truth, with the noise the step held; its
            # noise block is zero at grid times, where the step's noise is dropped (and a
            # fresh one enters below).
            state, F, D = linearised_flow(system, state, noise[:, step], event.pieces)
            A = augmented_transition(F, D, event.fresh_noise)
            cov = A @ cov @ np.swapaxes(A, 1, 2)
        if event.fresh_noise:
            step = int(np.searchsorted(grid, event.time))
            state = truth[:, step]  # back onto the exact truth at every grid time
            cov[:, n:, :] = 0.0
            cov[:, :, n:] = 0.0
            cov[:, n:, n:] = scenario.input_noise_cov
        if event.records.size:
            cov = _information_update(system, cov, state, event, ~missing[:, event.records])
        if event.fresh_noise:
            grid_cov[:, step] = cov[:, :n, :n]
    return LinearisedAtTruth(
        t=grid, cov=_average(grid_cov, average), runs_cov=grid_cov, average=average
    )


def _check_average(average: str) -> None:
    if average not in ("information", "covariance"):
        raise ValueError(f"average must be 'information' or 'covariance', got {average!r}")


def _average(runs_cov: NDArray, average: str) -> NDArray:
    """The runs' covariances averaged as information (inverted back) or as they are."""
    _check_average(average)
    if average == "information":
        return symmetrize(np.linalg.inv(np.linalg.inv(runs_cov).mean(axis=0)))
    return symmetrize(runs_cov.mean(axis=0))


def _information_update(
    system: System, cov: NDArray, state: NDArray, event, present: NDArray
) -> NDArray:
    """``P <- (P^-1 + H^T R^-1 H)^-1`` as ``P - C S^-1 C^T`` (``P`` may be singular)."""
    n = system.state_size
    rows = system.measurement_jacobian(state, event.sensors) * present[:, :, None]
    # C = P H^T and S = H P H^T + R, with H zero in the noise's columns.
    cross = cov[:, :, :n] @ np.swapaxes(rows, 1, 2)
    innovation_cov = rows @ cross[:, :n] + np.diag(event.variances)
    gain_t = np.linalg.solve(innovation_cov, np.swapaxes(cross, 1, 2))
    return symmetrize(cov - cross @ gain_t)


def _with_sensors(scenario: Scenario, sensors: Sequence[Sensor]) -> Scenario:
    """``scenario`` with other sensors of the same names and periods."""
    sensors = tuple(sensors)
    if not all(isinstance(sensor, Sensor) for sensor in sensors):
        raise TypeError("sensors must be a sequence of Sensor")
    periods = {sensor.name: sensor.period for sensor in scenario.sensors}
    if {sensor.name: sensor.period for sensor in sensors} != periods or len(sensors) != len(
        periods
    ):
        raise ValueError(
            f"sensors must have the names and periods of the scenario's, {periods}: the "
            "samples' times are the truths'"
        )
    return replace(scenario, sensors=sensors)
