"""The extended Kalman filter, with an optional iterated (Gauss-Newton) update.

Prediction from one event to the next linearises the discrete step about the current
mean: over each piece of constant nominal torque ``u``, ``x <- f_d(x, u + w)`` with the
Jacobians ``F = df_d/dx`` and ``D = df_d/dw`` composed over the pieces. On the augmented
state ``x^a = (x, w)``, inside a grid step the noise ``w`` stays (it is the same until the
step ends), and at a grid time it is replaced by the next step's fresh noise:

    A = [[F, D], [0, I]]  inside a step,   A = [[F, D], [0, 0]]  at a grid time,
    P^a <- A P^a A^T  (+ blockdiag(0, Q) at a grid time).

So the noise's effect over a whole step is ``D Q D^T``, and a sample inside the step
also tells the filter about that step's ``w``. The update is the Kalman update of the
samples present at the event, stacked, in Joseph form (:func:`agv.filters.gaussian.correct`).

With ``iterations > 1`` the update is iterated (Bell and Cathey 1993): the measurement
function is relinearised about the updated mean, ``x_(i+1) = x^- + K_i (z - h(x_i) -
H_i (x^- - x_i))``, which is the Gauss-Newton method for the maximum a posteriori state.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import count
from agv.filters import mixture
from agv.filters.forward import Decide, Prediction, Store, check_store, forward
from agv.filters.gaussian import Correction, correct, symmetrize, wrap_columns
from agv.filters.presets import COMPONENTS, GATE
from agv.filters.problem import Problem, prepare, single_gaussian_settings
from agv.filters.result import FilterResult
from agv.filters.system import System
from agv.filters.timeline import Event, Timing
from agv.measurements import Measurements
from agv.model import Method, Variant
from agv.scenario import Scenario


def ekf(
    measurements: Measurements,
    scenario: Scenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None = None,
    method: Method = "rk4",
    timing: Timing = "exact",
    variant: Variant = "derived",
    slips: Collection[str] = (),
    gate: float | None = GATE,
    components: int = COMPONENTS,
    store: Store = "all",
    iterations: int = 1,
    system: System | None = None,
) -> FilterResult:
    """Extended Kalman filter of one run or of a batch of runs.

    Parameters
    ----------
    measurements : Measurements
        The samples; a batch (values of shape (runs, n)) is filtered run by run, all at
        once. A NaN sample is missing and skipped, in exactly the runs where it is NaN.
    scenario : Scenario
        The nominal inputs, the input-noise covariance ``Q``, the sensors' variances, the
        grid and ``P0``.
    x0 : array_like, shape (6,) or (runs, 6)
        Initial mean: a run's ``x0_estimate`` (starting at the truth would hide the
        transient). One mean serves every run of a batch.
    P0 : array_like, shape (6, 6), optional
        Initial covariance, symmetric positive definite; the scenario's by default.
    method : {"rk4", "euler"}
        Discretisation of each prediction interval (the report: Euler).
    timing : {"exact", "tick"}
        Samples at their own times with the input profile's exact edges, or the report's
        scheme on the 0.05 s grid (see :mod:`agv.filters.timeline`).
    variant : {"derived", "report"}
        The filter's equations of motion.
    slips : collection of str
        The report's EKF-listing slips to reproduce, from
        :data:`agv.filters.system.SLIPS`; none by default.
    gate : float or None
        Probability of the chi-square gate on each sample's innovation: a sample outside
        ``chi2.ppf(gate, 1)`` of its innovation variance is rejected (and reported in the
        result); ``None`` uses every sample. On by default (:data:`~agv.filters.presets.GATE`).
    components : int
        Gaussian-sum components of the prior, split along the heading
        (:mod:`agv.filters.mixture`); 1 is a single Gaussian. The default,
        :data:`~agv.filters.presets.COMPONENTS`, is the Monte Carlo chapter's recommended
        configuration; ``**agv.filters.PLAIN`` gives the plain, ungated filter and
        ``**agv.filters.REPORT`` the report's configuration.
    store : {"all", "smoother", "grid"}
        Keep every event's moments and transition Jacobians; or what a smoother needs, no
        Jacobians; or only the moments at the grid times and the innovations (a Monte Carlo
        evaluation, in a fraction of the memory).
    iterations : int
        Gauss-Newton iterations of each update; 1 is the plain EKF.
    system : System, optional
        A model of one's own (for example :class:`agv.filters.system.LinearSystem`)
        instead of the AGV; ``method``, ``variant`` and ``slips`` must then keep their
        defaults.

    Returns
    -------
    FilterResult

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type, shape or value; the message names the argument.
    """
    count(iterations, "iterations")
    options = {"method": method, "timing": timing, "variant": variant, "slips": slips}
    check_store(store)
    options |= {"store": store, "gate": gate, "iterations": iterations, "system": system}
    return mixture.filter_prior(_run, measurements, scenario, x0, P0, components, options)


def _run(
    measurements: Measurements,
    scenario: Scenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None,
    method: Method,
    timing: Timing,
    variant: Variant,
    slips: Collection[str],
    gate: float | None,
    iterations: int,
    system: System | None,
    groups: mixture.Groups | None,
    store: Store,
) -> FilterResult:
    """The EKF of :func:`ekf` on a single Gaussian prior (per run, or per component of
    ``groups``)."""
    options = {"method": method, "timing": timing, "variant": variant, "slips": slips}
    problem = prepare(measurements, scenario, x0, P0=P0, gate=gate, system=system, **options)
    settings = single_gaussian_settings(problem, options, iterations=int(iterations))
    return forward(
        problem,
        "ekf" if iterations == 1 else "iekf",
        settings,
        lambda mean, cov, event: _predict(problem, mean, cov, event),
        lambda mean, cov, event, values, decide: _update(
            problem, mean, cov, event, values, iterations, decide
        ),
        keeps_transition=True,
        groups=groups,
        store=store,
    )


def _predict(problem: Problem, mean: NDArray, cov: NDArray, event: Event) -> Prediction:
    system = problem.system
    n = system.state_size
    x, w = mean[:, :n], mean[:, n:]
    F = D = None
    for duration, nominal in event.pieces:
        x, F_piece, D_piece = system.flow_jacobians(x, nominal + w, duration)
        if F is None:
            F, D = F_piece, D_piece
        else:
            F, D = F_piece @ F, F_piece @ D + D_piece
    A = np.zeros_like(cov)
    A[:, :n, :n] = F
    A[:, :n, n:] = D
    predicted = np.empty_like(mean)
    predicted[:, :n] = x
    if event.fresh_noise:
        predicted[:, n:] = 0.0
    else:
        A[:, n:, n:] = np.eye(system.noise_size)
        predicted[:, n:] = w
    cross = cov @ np.swapaxes(A, 1, 2)
    predicted_cov = A @ cross
    if event.fresh_noise:
        predicted_cov[:, n:, n:] = problem.Q
    return Prediction(predicted, symmetrize(predicted_cov), cross, A)


def _update(
    problem: Problem,
    mean: NDArray,
    cov: NDArray,
    event: Event,
    values: NDArray,
    iterations: int,
    decide: Decide,
) -> Correction:
    system = problem.system
    n = system.state_size
    sensors = event.sensors
    angle_rows = tuple(i for i, name in enumerate(sensors) if name in system.angle_sensors)
    noise = np.diag(event.variances)
    prior = mean[:, :n]
    point = prior
    first = used = rejected = None
    for iteration in range(iterations):
        outputs, rows = system.measure_and_jacobian(point, sensors)
        H = np.zeros((mean.shape[0], len(sensors), mean.shape[1]))
        H[:, :, :n] = rows
        residual = wrap_columns(values - outputs, angle_rows)
        if iteration:
            residual = residual - (rows @ (prior - point)[:, :, None])[:, :, 0]
        cross = cov @ np.swapaxes(H, 1, 2)
        innovation_cov = H @ cross + noise
        if used is None:
            used, rejected = decide(values, residual, innovation_cov)
        correction = correct(
            mean, cov, residual, cross, innovation_cov, event.variances, used, rejected, H
        )
        if first is None:
            first = correction
        point = correction.mean[:, :n]
    if iterations == 1:
        return correction
    # The innovation statistics are those of the prediction, before any iteration.
    return dataclasses.replace(
        correction,
        innovation=first.innovation,
        innovation_cov=first.innovation_cov,
        nis=first.nis,
    )
