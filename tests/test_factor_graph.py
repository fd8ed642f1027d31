"""GTSAM's factor graph of the unicycle: its odometry factors and its solution."""

import gtsam
import numpy as np
import pytest

from agv.factor_graph import batch_solution, odometry_factor_moments
from agv.unicycle import UnicycleRanges

BEACONS = {"range_0": (-20.0, 5.0), "range_1": (15.0, -10.0), "range_5": (5.0, 25.0)}
Q = np.diag([0.01, 0.001])


def test_odometry_covariance_is_the_input_noise_through_gtsam_s_own_error():
    model = UnicycleRanges(BEACONS)
    inputs = np.array([[1.2, 0.4], [0.5, -2.0], [2.0, 1e-8]])
    intervals = np.array([0.2, 0.5, 0.1])
    arcs, covariances = odometry_factor_moments(model, inputs, intervals, Q)
    origin = np.zeros((1, 3))
    for arc, cov, u, h in zip(arcs, covariances, inputs, intervals, strict=True):
        # GTSAM's between error, log(arc^-1 arc(u + w)), is J w to first order in the
        # input error w: its covariance must be J Q J^T.
        jacobian = np.empty((3, 2))
        for i in range(2):
            delta = np.zeros(2)
            delta[i] = 1e-6
            errors = []
            for sign in (1, -1):
                moved = model.flow(origin, (u + sign * delta)[None], float(h))[0]
                errors.append(gtsam.Pose2(*arc).between(gtsam.Pose2(*moved)))
            jacobian[:, i] = (gtsam.Pose2.Logmap(errors[0]) - gtsam.Pose2.Logmap(errors[1])) / 2e-6
        assert np.allclose(cov, jacobian @ Q @ jacobian.T, rtol=1e-6, atol=1e-12)
        # A unicycle's arc: rank 2 (its sideways drift is its turn's).
        assert np.linalg.matrix_rank(cov, tol=1e-12 * np.abs(cov).max()) == 2


def exact_run(scale=1.07, biases=None):
    """A noise-free run: the arcs of known inputs, ranges read exactly between them."""
    model = UnicycleRanges(BEACONS, scale, biases or {})
    grid = np.round(np.arange(0, 201) * 0.1, 12)
    inputs = np.c_[np.full(200, 1.5), 0.4 * np.sin(grid[:-1] / 3.0)]
    path = [np.array([[2.0, -1.0, 0.3]])]
    for u, h in zip(inputs, np.diff(grid), strict=True):
        path.append(model.flow(path[-1], u[None], h))
    path = np.concatenate(path)
    times = grid[:-1] + 0.037
    sensors = np.array(list(BEACONS))[np.arange(times.size) % 3]
    index = np.arange(times.size)
    poses = np.concatenate([model.flow(path[k][None], inputs[k][None], 0.037) for k in index])
    values = np.array(
        [model.measure(p[None], (s,))[0, 0] for p, s in zip(poses, sensors, strict=True)]
    )
    return model, grid, inputs, path, times, sensors, values


def test_the_solution_of_exact_data_is_the_true_path_from_a_wrong_start():
    model, grid, inputs, path, times, sensors, values = exact_run(1.07, {"range_1": 0.8})
    rng = np.random.default_rng(4)
    start = path + np.c_[rng.normal(0, 1.0, (path.shape[0], 2)), rng.normal(0, 0.1, path.shape[0])]
    solution = batch_solution(
        model, grid, inputs, Q, times, sensors, values, dict.fromkeys(BEACONS, 0.25),
        path[0], np.diag([1.0, 1.0, 0.1]), start, marginals=True,
    )  # fmt: skip
    assert solution.final_error < 1e-6 < solution.initial_error
    assert np.allclose(solution.x[:, :2], path[:, :2], atol=1e-4)
    assert np.allclose(solution.x[:, 2], path[:, 2], atol=1e-5)
    assert solution.P.shape == (grid.size, 3, 3)
    assert np.all(np.linalg.eigvalsh(solution.P) > 0)


def test_a_calibration_state_is_refused():
    model, grid, inputs, path, times, sensors, values = exact_run()
    with pytest.raises(ValueError, match="known calibrations"):
        batch_solution(
            UnicycleRanges(BEACONS, turn_calibration="bias"), grid, inputs, Q, times, sensors,
            values, dict.fromkeys(BEACONS, 0.25), path[0], np.eye(3), path,
        )  # fmt: skip
    with pytest.raises(ValueError, match="initial"):
        batch_solution(
            model, grid, inputs, Q, times, sensors, values, dict.fromkeys(BEACONS, 0.25),
            path[0], np.eye(3), path[1:],
        )  # fmt: skip
