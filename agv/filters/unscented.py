"""The unscented Kalman filter, on the state augmented with each step's input noise.

:func:`ukf` checks its arguments once (:func:`agv.filters.problem.prepare`) and runs the
loop :func:`run` over the events of the timeline: at each event sigma points of the
previous moments pushed through the model (:func:`predict`), then fresh sigma points of
the predicted moments through the sensors (:func:`update`).

The report's UKF augments the state with the torque noise (``n_a = 8``) and pushes
``2 n_a + 1`` sigma points through the model. Here the augmentation is also what carries
the noise exactly: inside a grid step the points keep their noise coordinates, so a sample
inside the step updates the joint distribution of state and noise, and at a grid time the
noise is replaced by the next step's fresh ``N(0, Q)`` (see :mod:`agv.filters.augmented`).

* Sigma points come from a Cholesky factor of the covariance, or from its symmetric
  eigen-decomposition when the factor does not exist (counted in the result).
* All points of all runs go through the model in one vectorised call per piece.
* Angles are averaged as the weighted mean of their offsets from the central point,
  wrapped: ``m = X_0 + sum_i W_i wrap(X_i - X_0)``, which is the weighted mean itself
  whenever the points lie within ``pi`` of the centre. A bare ``atan2`` of weighted sines
  and cosines (the report's choice) is another estimator: it returns the mean wrapped into
  ``(-pi, pi]`` (the report's angle estimate jumped by ``2 pi``), it is biased for spread
  points (the mean of the sines is not the sine of the mean), and with a negative centre
  weight (``alpha < 1``; with the report's ``alpha = 1``, ``W_m^(0) = 0``) a wide spread
  can turn it by ``pi``.
* Every update draws fresh sigma points from the predicted moments.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv.filters import record
from agv.filters.augmented import flow
from agv.filters.gate import Gate
from agv.filters.gaussian import Correction, correct, square_root, symmetrize, wrap
from agv.filters.options import Store, UkfOptions
from agv.filters.presets import COMPONENTS, GATE
from agv.filters.problem import Problem, prepare
from agv.filters.record import Prediction
from agv.filters.result import FilterResult
from agv.filters.system import FilterScenario, System
from agv.filters.timeline import Event, Timing
from agv.measurements import Measurements
from agv.model import Method, Variant
from agv.unscented import UnscentedWeights, sigma_offsets, unscented_weights


def ukf(
    measurements: Measurements,
    scenario: FilterScenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None = None,
    alpha: float = 1.0,
    beta: float = 2.0,
    kappa: float = 0.0,
    method: Method = "rk4",
    timing: Timing = "exact",
    variant: Variant = "derived",
    slips: Collection[str] = (),
    gate: float | None = GATE,
    components: int = COMPONENTS,
    store: Store = "all",
    system: System | None = None,
    lateral_components: int = 1,
    reopen: int | None = None,
    clutter: Mapping[str, float] | None = None,
    merge: float | None = None,
    prune: float | None = None,
) -> FilterResult:
    """Unscented Kalman filter of one run or of a batch of runs.

    Parameters
    ----------
    measurements, scenario, x0, P0, method, timing, variant, slips, gate, system
        As for :func:`agv.filters.ekf`.
    components, store, lateral_components, reopen, clutter, merge, prune
        As for :func:`agv.filters.ekf`.
    alpha, beta, kappa : float
        The scaled unscented transform's parameters (:func:`agv.unscented.unscented_weights`);
        the defaults are the report's.

    Returns
    -------
    FilterResult
        With :attr:`~agv.filters.result.FilterResult.sqrt_fallbacks` counting the square
        roots that needed the eigen-decomposition.

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type, shape or value; the message names the argument.
    """
    options = UkfOptions(
        method=method, timing=timing, variant=variant, slips=slips, gate=gate,
        components=components, store=store, lateral_components=lateral_components,
        reopen=reopen, clutter=clutter, merge=merge, prune=prune, alpha=alpha, beta=beta,
        kappa=kappa,
    )  # fmt: skip
    problem = prepare(measurements, scenario, x0, P0=P0, system=system, options=options)
    return run(problem, options)


def run(problem: Problem, options: UkfOptions) -> FilterResult:
    """The UKF over the events of a prepared problem: predict into each event with the
    sigma points of the previous moments, then update with those of the predicted ones.
    ``problem`` may be reused for other options of the same data."""
    system, events = problem.system, problem.timeline.events
    weights = unscented_weights(problem.augmented_size, options.alpha, options.beta, options.kappa)
    mean, cov = problem.prior()
    recorder = record.start(problem, options, mean, cov)
    for j, event in enumerate(events):
        if j:
            points = SigmaPoints.of(mean, cov, weights)
            recorder.fell_back(points.fallback)
            prediction = predict(system, points, event, problem.Q)
            mean, cov = prediction.mean, prediction.cov
            recorder.predicted(j, prediction)
        if event.records.size:
            points = SigmaPoints.of(mean, cov, weights)
            recorder.fell_back(points.fallback)
            samples = recorder.values[:, event.records]
            correction = update(system, points, event, samples, recorder.gate)
            mean, cov = correction.mean, correction.cov
            recorder.updated(j, event, correction)
        mean, cov = recorder.filtered(j, mean, cov)
    return recorder.result("ukf", options)


class SigmaPoints(NamedTuple):
    """The sigma points of every run's Gaussian ``N(mean, cov)`` (a named tuple: one is
    made before every prediction and every update).

    Attributes
    ----------
    mean : numpy.ndarray, shape (R, n_a)
    cov : numpy.ndarray, shape (R, n_a, n_a)
    points : numpy.ndarray, shape (R, 2 n_a + 1, n_a)
        ``mean + offsets``, the central point first.
    offsets : numpy.ndarray, shape (R, 2 n_a + 1, n_a)
        From :func:`agv.unscented.sigma_offsets`.
    weights : UnscentedWeights
    fallback : numpy.ndarray of bool, shape (R,)
        The runs whose covariance had no Cholesky factor
        (:func:`~agv.filters.gaussian.square_root`).
    """

    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    points: NDArray[np.float64]
    offsets: NDArray[np.float64]
    weights: UnscentedWeights
    fallback: NDArray[np.bool_]

    @classmethod
    def of(cls, mean: NDArray, cov: NDArray, weights: UnscentedWeights) -> SigmaPoints:
        """Fresh sigma points of the moments ``mean, cov`` of every run."""
        root, fallback = square_root(cov)
        offsets = sigma_offsets(root, weights)
        return cls(mean, cov, mean[:, None, :] + offsets, offsets, weights, fallback)


def predict(system: System, points: SigmaPoints, event: Event, Q: NDArray) -> Prediction:
    """The prediction into ``event``: the sigma points of the previous moments through the
    model over the event's pieces (:func:`agv.filters.augmented.flow`), of every run.

    With ``X_i = (x_i, w_i)`` the points and ``Y_i = f_d(x_i, u + w_i)`` their images,

        x^-  = sum_i W_m^(i) Y_i   (angles as wrapped offsets, :func:`weighted_moments`),
        P^-  = sum_i W_c^(i) (Y_i - x^-) (Y_i - x^-)^T,
        C    = sum_i W_c^(i) (X_i - m) (Y^a_i - x^a-)^T,

    on the augmented state: inside a grid step the points keep their noise coordinates,
    ``Y^a_i = (Y_i, w_i)``; at a grid time the noise is replaced by a fresh ``N(0, Q)``,
    independent of the state (``P^a- = blockdiag(P^-, Q)``).

    Returns
    -------
    Prediction
        With ``cross_cov = C``, what the unscented RTS smoother needs.
    """
    n = system.state_size
    weights = points.weights
    runs, count, size = points.points.shape
    x = points.points[:, :, :n].reshape(runs * count, n)
    w = points.points[:, :, n:].reshape(runs * count, size - n)
    x = flow(system, x, w, event.pieces).reshape(runs, count, n)
    if event.fresh_noise:
        x_mean, x_dev = weighted_moments(x, weights, system.angle_states)
        predicted = np.zeros((runs, size))
        predicted[:, :n] = x_mean
        deviations = np.zeros_like(points.points)
        deviations[:, :, :n] = x_dev
        predicted_cov = _weighted_outer(weights.covariance, deviations, deviations)
        predicted_cov[:, n:, n:] = Q
    else:
        propagated = np.concatenate([x, points.points[:, :, n:]], axis=2)
        predicted, deviations = weighted_moments(propagated, weights, system.angle_states)
        predicted_cov = _weighted_outer(weights.covariance, deviations, deviations)
    cross = _weighted_outer(weights.covariance, points.offsets, deviations)
    return Prediction(predicted, symmetrize(predicted_cov), cross)


def update(
    system: System, points: SigmaPoints, event: Event, values: NDArray, gate: Gate
) -> Correction:
    """The update at ``event`` with its samples ``values`` (R, k): the sigma points of the
    predicted moments through the sensors, of every run.

    With ``Z_i = h(X_i)`` the points' readings,

        z^ = sum_i W_m^(i) Z_i   (angle rows as wrapped offsets),
        S  = sum_i W_c^(i) (Z_i - z^) (Z_i - z^)^T + R,
        C  = sum_i W_c^(i) (X_i - m) (Z_i - z^)^T,
        K  = C S^-1,   x^+ = m + K (z - z^),   P^+ = P - K S K^T,

    over the samples the gate lets through (:mod:`agv.filters.gate`).

    Returns
    -------
    Correction
    """
    n = system.state_size
    weights = points.weights
    runs, count, _ = points.points.shape
    sensors = event.sensors
    angle_rows = tuple(i for i, name in enumerate(sensors) if name in system.angle_sensors)
    outputs = system.measure(points.points[:, :, :n].reshape(runs * count, n), sensors)
    predicted, deviations = weighted_moments(
        outputs.reshape(runs, count, len(sensors)), weights, angle_rows
    )
    innovation_cov = _weighted_outer(weights.covariance, deviations, deviations) + np.diag(
        event.variances
    )
    cross = _weighted_outer(weights.covariance, points.offsets, deviations)
    innovation = values - predicted
    if angle_rows:
        innovation[:, angle_rows] = wrap(innovation[:, angle_rows])
    used, rejected = gate.select(event, values, innovation, innovation_cov)
    return correct(
        points.mean, points.cov, innovation, cross, innovation_cov, event.variances, used, rejected
    )


def weighted_moments(
    points: NDArray, weights: UnscentedWeights, angles: tuple[int, ...]
) -> tuple[NDArray, NDArray]:
    """Weighted mean of sigma points and their deviations from it, angles wrapped.

    Parameters
    ----------
    points : numpy.ndarray, shape (R, 2 n + 1, d)
        The transformed points, the central one first.
    weights : UnscentedWeights
    angles : tuple of int
        Which of the ``d`` coordinates are angles.

    Returns
    -------
    mean : numpy.ndarray, shape (R, d)
    deviations : numpy.ndarray, shape (R, 2 n + 1, d)
    """
    mean = weights.mean @ points
    if angles:
        centre = points[:, 0, angles]
        offsets = wrap(points[:, :, angles] - centre[:, None, :])
        mean[:, angles] = centre + weights.mean @ offsets
    deviations = points - mean[:, None, :]
    if angles:
        deviations[:, :, angles] = wrap(deviations[:, :, angles])
    return mean, deviations


def _weighted_outer(weights: NDArray, left: NDArray, right: NDArray) -> NDArray:
    """``sum_i W_i a_i b_i^T`` of every run, shape (R, da, db)."""
    return np.swapaxes(left * weights[None, :, None], 1, 2) @ right
