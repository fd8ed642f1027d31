"""A peer from outside the book: GTSAM's factor graph of the unicycle ranged to beacons.

The same model as the filters' (:class:`agv.unicycle.UnicycleRanges` with known
calibrations), written as GTSAM (Dellaert and Kaess 2017) writes it, and solved for the
whole path at once by Levenberg-Marquardt:

* a pose variable ``X_k`` at every odometry time, with a prior ``N(x0, P0)`` on ``X_0``;
* between consecutive poses, the odometry's arc over the interval (the unicycle's exact
  flow from the origin), with the covariance that the input noise ``Q``, held over the
  interval, gives it to first order: ``J Q J^T``, ``J`` the arc's Jacobian in the inputs,
  in the arc's own frame. A unicycle's arc has a covariance of rank 2 (its sideways drift
  is its turn's); GTSAM needs rank 3, so a small isotropic ``regularisation`` is added;
* each range as a range factor from the pose at its own time, which is the pose of the
  interval's start carried by the interval's nominal arc (GTSAM's range factor with a
  body-to-sensor transform); only the input noise of that part of one interval is left
  out. The range is measured ``(z - c_b) / s`` with standard deviation ``sigma / s``, which
  is the same Gaussian likelihood as ``z = s d + c_b + noise``;
* the beacons are variables held at their surveyed positions by priors of standard
  deviation ``BEACON_STD`` (GTSAM's range factor needs the point to be a variable).

GTSAM is imported only when :func:`batch_solution` is called.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv.unicycle import POSE_NAMES, UnicycleRanges

#: Standard deviation of the priors that hold the beacons at their surveyed places, m.
BEACON_STD = 1e-4
#: Added to each odometry factor's covariance: standard deviations on the arc's
#: translation, m, and turn, rad.
REGULARISATION = (1e-3, 1e-4)


@dataclass(frozen=True, eq=False)
class BatchSolution:
    """GTSAM's solution of the whole path.

    Attributes
    ----------
    t : numpy.ndarray, shape (K + 1,)
        The odometry times, s.
    x : numpy.ndarray, shape (K + 1, 3)
        The poses ``(x, y, theta)`` of the maximum a posteriori path, heading wrapped.
    P : numpy.ndarray or None, shape (K + 1, 3, 3)
        Their marginal covariances in ``(x, y, theta)`` (Laplace approximation), when asked.
    initial_error, final_error : float
        The graph's error (half the sum of the squared whitened residuals) at the start
        and at the solution.
    iterations : int
        Levenberg-Marquardt iterations.
    cpu_time : float
        CPU time of the optimisation, s (building the graph and the marginals excluded).
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    P: NDArray[np.float64] | None
    initial_error: float
    final_error: float
    iterations: int
    cpu_time: float


def odometry_factor_moments(
    system: UnicycleRanges, inputs: NDArray, intervals: NDArray, Q: NDArray
) -> tuple[NDArray, NDArray]:
    """Each interval's arc as a relative pose, and its covariance in the arc's frame.

    Returns
    -------
    arcs : numpy.ndarray, shape (K, 3)
        ``(dx, dy, dtheta)`` in the frame of the interval's start.
    covariances : numpy.ndarray, shape (K, 3, 3)
        ``J Q J^T`` with ``J`` the Jacobian of GTSAM's error (the arc's own frame) in the
        inputs; rank 2 (see the module's docstring).
    """
    origin = np.zeros((1, system.state_size))
    arcs = np.empty((intervals.size, 3))
    jacobians = np.empty((intervals.size, 3, 2))
    for k, (u, h) in enumerate(zip(inputs, intervals, strict=True)):
        arc, _, D = system.flow_jacobians(origin, u[None], float(h))
        arcs[k] = arc[0, :3]
        jacobians[k] = D[0, :3]
    cos, sin = np.cos(arcs[:, 2]), np.sin(arcs[:, 2])
    # GTSAM's between error is log(measured^-1 X_k^-1 X_k+1): translations in the frame
    # at the end of the measured arc.
    rotated = jacobians.copy()
    rotated[:, 0] = cos[:, None] * jacobians[:, 0] + sin[:, None] * jacobians[:, 1]
    rotated[:, 1] = -sin[:, None] * jacobians[:, 0] + cos[:, None] * jacobians[:, 1]
    return arcs, rotated @ Q @ np.swapaxes(rotated, 1, 2)


def batch_solution(
    system: UnicycleRanges,
    grid: ArrayLike,
    inputs: ArrayLike,
    input_noise_cov: ArrayLike,
    range_times: ArrayLike,
    range_sensors: ArrayLike,
    range_values: ArrayLike,
    variances: Mapping[str, float],
    x0: ArrayLike,
    P0: ArrayLike,
    initial: ArrayLike,
    *,
    regularisation: tuple[float, float] = REGULARISATION,
    max_iterations: int = 100,
    marginals: bool = False,
) -> BatchSolution:
    """The maximum a posteriori path of the unicycle, by GTSAM's Levenberg-Marquardt.

    Parameters
    ----------
    system : UnicycleRanges
        The model, with its calibrations known (no calibration states).
    grid : array_like, shape (K + 1,)
        The odometry times, s.
    inputs : array_like, shape (K, 2)
        Speed, m/s, and turn rate, rad/s, on each interval.
    input_noise_cov : array_like, shape (2, 2)
        Covariance of the input noise held over each interval.
    range_times, range_sensors, range_values : array_like, shape (n,)
        The ranges: times, s, sensor names, values, m.
    variances : mapping of str to float
        Each range sensor's noise variance, m^2.
    x0 : array_like, shape (3,)
        Prior mean of the first pose.
    P0 : array_like, shape (3, 3)
        Its covariance in ``(x, y, theta)``.
    initial : array_like, shape (K + 1, 3)
        The path the optimisation starts from (dead reckoning, or a filter's path).
    regularisation : (float, float)
        See :data:`REGULARISATION`.
    max_iterations : int
        Levenberg-Marquardt's limit.
    marginals : bool
        Whether to compute every pose's marginal covariance (slower).

    Returns
    -------
    BatchSolution

    Raises
    ------
    ValueError
        If the system estimates its calibration, or an array has the wrong shape.
    ModuleNotFoundError
        If gtsam is not installed.
    """
    import gtsam  # only this peer needs it, and importing it takes a moment

    if system.state_size != len(POSE_NAMES):
        raise ValueError("system: the factor graph takes known calibrations, not their states")
    grid = np.asarray(grid, dtype=float)
    inputs = np.asarray(inputs, dtype=float)
    intervals = np.diff(grid)
    if inputs.shape != (intervals.size, 2):
        raise ValueError(f"inputs must have shape ({intervals.size}, 2), got {inputs.shape}")
    initial = np.asarray(initial, dtype=float)
    if initial.shape != (grid.size, 3):
        raise ValueError(f"initial must have shape ({grid.size}, 3), got {initial.shape}")
    Q = np.asarray(input_noise_cov, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    P0 = np.asarray(P0, dtype=float)
    pose_key = gtsam.symbol_shorthand.X
    beacon_key = gtsam.symbol_shorthand.L

    graph = gtsam.NonlinearFactorGraph()
    values = gtsam.Values()
    # The prior's covariance in the first pose's own frame (GTSAM's tangent space).
    turn = _frame(x0[2])
    graph.add(
        gtsam.PriorFactorPose2(
            pose_key(0), gtsam.Pose2(*x0), gtsam.noiseModel.Gaussian.Covariance(turn.T @ P0 @ turn)
        )
    )
    arcs, covariances = odometry_factor_moments(system, inputs, intervals, Q)
    floor = np.diag(np.square([regularisation[0], regularisation[0], regularisation[1]]))
    for k, (arc, cov) in enumerate(zip(arcs, covariances, strict=True)):
        noise = gtsam.noiseModel.Gaussian.Covariance(cov + floor)
        graph.add(gtsam.BetweenFactorPose2(pose_key(k), pose_key(k + 1), gtsam.Pose2(*arc), noise))
    for k, pose in enumerate(initial):
        values.insert(pose_key(k), gtsam.Pose2(*pose))

    names = system.sensor_names
    beacon_noise = gtsam.noiseModel.Isotropic.Sigma(2, BEACON_STD)
    for i, name in enumerate(names):
        place = gtsam.Point2(*system.beacons[name])
        graph.add(gtsam.PriorFactorPoint2(beacon_key(i), place, beacon_noise))
        values.insert(beacon_key(i), place)
    range_times = np.asarray(range_times, dtype=float)
    range_values = np.asarray(range_values, dtype=float)
    range_sensors = np.asarray(range_sensors, dtype=str)
    index = np.clip(np.searchsorted(grid, range_times, side="right") - 1, 0, intervals.size - 1)
    origin = np.zeros((1, system.state_size))
    scale = system.range_scale
    for t, name, z, k in zip(range_times, range_sensors, range_values, index, strict=True):
        if np.isnan(z):
            continue
        offset = system.flow(origin, inputs[k][None], float(t - grid[k]))[0, :3]
        noise = gtsam.noiseModel.Isotropic.Sigma(1, float(np.sqrt(variances[name])) / scale)
        graph.add(
            gtsam.RangeFactorWithTransform2D(
                pose_key(int(k)),
                beacon_key(names.index(name)),
                float((z - system.range_biases[name]) / scale),
                noise,
                gtsam.Pose2(*offset),
            )
        )

    parameters = gtsam.LevenbergMarquardtParams()
    parameters.setMaxIterations(int(max_iterations))
    optimizer = gtsam.LevenbergMarquardtOptimizer(graph, values, parameters)
    start = time.process_time()
    result = optimizer.optimize()
    cpu_time = time.process_time() - start
    poses = np.array([_pose(result.atPose2(pose_key(k))) for k in range(grid.size)])
    covariance = None
    if marginals:
        marginal = gtsam.Marginals(graph, result)
        covariance = np.empty((grid.size, 3, 3))
        for k in range(grid.size):
            frame = _frame(poses[k, 2])
            covariance[k] = frame @ marginal.marginalCovariance(pose_key(k)) @ frame.T
    return BatchSolution(
        t=grid,
        x=poses,
        P=covariance,
        initial_error=float(graph.error(values)),
        final_error=float(graph.error(result)),
        iterations=int(optimizer.iterations()),
        cpu_time=cpu_time,
    )


def _frame(theta: float) -> NDArray[np.float64]:
    """``blockdiag(R(theta), 1)``: a pose's tangent (its own frame) to ``(x, y, theta)``."""
    cos, sin = np.cos(theta), np.sin(theta)
    return np.array([[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]])


def _pose(pose) -> tuple[float, float, float]:
    return (pose.x(), pose.y(), pose.theta())
