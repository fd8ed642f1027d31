"""The unscented Kalman filter, on the state augmented with each step's input noise.

The report's UKF augments the state with the torque noise (``n_a = 8``) and pushes
``2 n_a + 1`` sigma points through the model. Here the augmentation is also what carries
the noise exactly: inside a grid step the points keep their noise coordinates, so a sample
inside the step updates the joint distribution of state and noise, and at a grid time the
noise is replaced by the next step's fresh ``N(0, Q)`` (see :mod:`agv.filters.timeline`).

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

from collections.abc import Collection

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import positive, real
from agv.filters import mixture
from agv.filters.forward import Decide, Prediction, Store, check_store, forward
from agv.filters.gaussian import Correction, correct, square_root, symmetrize, wrap
from agv.filters.presets import COMPONENTS, GATE
from agv.filters.problem import Problem, prepare, single_gaussian_settings
from agv.filters.result import FilterResult
from agv.filters.system import System
from agv.filters.timeline import Event, Timing
from agv.measurements import Measurements
from agv.model import Method, Variant
from agv.scenario import Scenario
from agv.unscented import UnscentedWeights, unscented_weights


def ukf(
    measurements: Measurements,
    scenario: Scenario,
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
) -> FilterResult:
    """Unscented Kalman filter of one run or of a batch of runs.

    Parameters
    ----------
    measurements, scenario, x0, P0, method, timing, variant, slips, gate, system
        As for :func:`agv.filters.ekf`.
    components, store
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
    positive(alpha, "alpha")
    real(beta, "beta")
    real(kappa, "kappa")
    options = {"method": method, "timing": timing, "variant": variant, "slips": slips}
    check_store(store)
    options |= {
        "store": store,
        "gate": gate,
        "system": system,
        "alpha": alpha,
        "beta": beta,
        "kappa": kappa,
    }
    return mixture.filter_prior(_run, measurements, scenario, x0, P0, components, options)


def _run(
    measurements: Measurements,
    scenario: Scenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None,
    alpha: float,
    beta: float,
    kappa: float,
    method: Method,
    timing: Timing,
    variant: Variant,
    slips: Collection[str],
    gate: float | None,
    system: System | None,
    groups: mixture.Groups | None,
    store: Store,
) -> FilterResult:
    """The UKF of :func:`ukf` on a single Gaussian prior (per run, or per component of
    ``groups``)."""
    options = {"method": method, "timing": timing, "variant": variant, "slips": slips}
    problem = prepare(measurements, scenario, x0, P0=P0, gate=gate, system=system, **options)
    weights = unscented_weights(problem.augmented_size, alpha, beta, kappa)
    fallbacks = np.zeros(problem.runs, dtype=int)

    def sigma_points(mean: NDArray, cov: NDArray) -> tuple[NDArray, NDArray]:
        root, fallback = square_root(cov)
        fallbacks[:] += fallback
        size = mean.shape[1]
        offsets = np.zeros((mean.shape[0], 2 * size + 1, size))
        offsets[:, 1 : size + 1] = weights.spread * np.swapaxes(root, 1, 2)
        offsets[:, size + 1 :] = -offsets[:, 1 : size + 1]
        return mean[:, None, :] + offsets, offsets

    settings = single_gaussian_settings(
        problem, options, alpha=float(alpha), beta=float(beta), kappa=float(kappa)
    )
    return forward(
        problem,
        "ukf",
        settings,
        lambda mean, cov, event: _predict(problem, weights, sigma_points, mean, cov, event),
        lambda mean, cov, event, values, decide: _update(
            problem, weights, sigma_points, mean, cov, event, values, decide
        ),
        keeps_transition=False,
        sqrt_fallbacks=lambda: fallbacks.copy(),
        groups=groups,
        store=store,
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


def _predict(
    problem: Problem,
    weights: UnscentedWeights,
    sigma_points,
    mean: NDArray,
    cov: NDArray,
    event: Event,
) -> Prediction:
    system = problem.system
    n = system.state_size
    runs, size = mean.shape
    points, offsets = sigma_points(mean, cov)
    count = points.shape[1]
    x = points[:, :, :n].reshape(runs * count, n)
    w = points[:, :, n:].reshape(runs * count, size - n)
    for duration, nominal in event.pieces:
        x = system.flow(x, nominal + w, duration)
    x = x.reshape(runs, count, n)
    if event.fresh_noise:
        x_mean, x_dev = weighted_moments(x, weights, system.angle_states)
        predicted = np.zeros_like(mean)
        predicted[:, :n] = x_mean
        deviations = np.zeros_like(points)
        deviations[:, :, :n] = x_dev
        predicted_cov = _weighted_outer(weights.covariance, deviations, deviations)
        predicted_cov[:, n:, n:] = problem.Q
    else:
        propagated = np.concatenate([x, points[:, :, n:]], axis=2)
        predicted, deviations = weighted_moments(propagated, weights, system.angle_states)
        predicted_cov = _weighted_outer(weights.covariance, deviations, deviations)
    cross = _weighted_outer(weights.covariance, offsets, deviations)
    return Prediction(predicted, symmetrize(predicted_cov), cross, None)


def _update(
    problem: Problem,
    weights: UnscentedWeights,
    sigma_points,
    mean: NDArray,
    cov: NDArray,
    event: Event,
    values: NDArray,
    decide: Decide,
) -> Correction:
    system = problem.system
    n = system.state_size
    runs = mean.shape[0]
    sensors = event.sensors
    angle_rows = tuple(i for i, name in enumerate(sensors) if name in system.angle_sensors)
    points, offsets = sigma_points(mean, cov)
    count = points.shape[1]
    outputs = system.measure(points[:, :, :n].reshape(runs * count, n), sensors)
    predicted, deviations = weighted_moments(
        outputs.reshape(runs, count, len(sensors)), weights, angle_rows
    )
    innovation_cov = _weighted_outer(weights.covariance, deviations, deviations) + np.diag(
        event.variances
    )
    cross = _weighted_outer(weights.covariance, offsets, deviations)
    innovation = values - predicted
    if angle_rows:
        innovation[:, angle_rows] = wrap(innovation[:, angle_rows])
    used, rejected = decide(values, innovation, innovation_cov)
    return correct(mean, cov, innovation, cross, innovation_cov, event.variances, used, rejected)
