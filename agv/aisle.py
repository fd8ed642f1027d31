"""The forklift driving straight down an aisle: a linear-Gaussian model, exactly solvable.

With the steering held straight (``psi = psi_dot = 0``) and the aisle along the fixed
``x`` axis (``theta = 0``), the equations of motion of :mod:`agv.model` become linear:

    x' = r_P phi_dot,    phi_dot' = tau_phi / J,

with ``J`` the drive's entry of the mass matrix at ``psi = 0`` (:func:`agv.model.mass_matrix`).
The gyroscope reads ``phi_dot`` and the lidar ``x``, both linearly. :func:`straight_aisle`
makes this model a :class:`agv.filters.LinearSystem` on the filters' six states (the
other four neither move nor are read), :func:`aisle_scenario` the report's drive torque,
input noise, gyroscope, lidar and initial uncertainty on it, and :func:`simulate_linear`
runs it. :func:`batch_posterior` conditions the whole path at once on the samples, the
answer that the Kalman filter and the RTS smoother compute recursively.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv import model
from agv.conditioning import condition, linear_joint
from agv.filters.system import LinearSystem
from agv.measurements import Measurements
from agv.params import VehicleParams
from agv.scenario import INITIAL_STD, InputProfile, Scenario, report_sensors

__all__ = [
    "AISLE_SENSORS",
    "LinearRun",
    "aisle_range",
    "aisle_range_jacobian",
    "aisle_scenario",
    "batch_posterior",
    "path_prior",
    "simulate_linear",
    "straight_aisle",
]

#: The sensors that read the straight drive: the gyroscope and the lidar's ``x``.
AISLE_SENSORS = ("phi_dot", "x")
_X, _PHI_DOT, _TAU_PHI = model.STATE_NAMES.index("x"), model.STATE_NAMES.index("phi_dot"), 0


def straight_aisle(params: VehicleParams | None = None) -> LinearSystem:
    """The forklift with the steering held straight, along the aisle, as a linear system.

    ``A`` has the single entry ``dx'/dphi_dot = r_P``, ``B`` the single entry
    ``dphi_dot'/dtau_phi = 1 / J``; the sensors ``"phi_dot"`` and ``"x"`` read their state.
    """
    params = VehicleParams() if params is None else params
    inertia = float(model.mass_matrix(np.zeros(6), params)[0, 0])
    A = np.zeros((6, 6))
    A[_X, _PHI_DOT] = params.rp
    B = np.zeros((6, 2))
    B[_PHI_DOT, _TAU_PHI] = 1.0 / inertia
    rows = {name: np.eye(6)[model.STATE_NAMES.index(name)] for name in AISLE_SENSORS}
    return LinearSystem(A, B, rows)


def aisle_scenario(duration: float = 5.0) -> Scenario:
    """The report's straight drive (``tau_phi = 10`` N m, no steering torque), its input
    noise and initial uncertainty, read by its gyroscope and the lidar's ``x``."""
    return Scenario(
        name="straight-aisle",
        description="The forklift drives off from rest down a straight aisle, the steering "
        "held straight, read by the gyroscope and the lidar's x.",
        duration=duration,
        inputs=InputProfile.pulses(10.0, ()),
        input_noise_cov=np.diag([3.6e-3, 1e-6]),
        sensors=tuple(s for s in report_sensors() if s.name in AISLE_SENSORS),
        x0=np.zeros(6),
        P0=np.diag(np.square(INITIAL_STD)),
    )


def _on_aisle(x: ArrayLike) -> NDArray[np.float64]:
    """States at rest at positions ``x`` (shape (k, 1)) on the aisle's axis, shape (k, 6)."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 1:
        raise ValueError(f"x must have shape (k, 1), got {x.shape}")
    states = np.zeros((x.shape[0], 6))
    states[:, _X] = x[:, 0]
    return states


def aisle_range(x: ArrayLike) -> NDArray[np.float64]:
    """The lidar's range to the reflector (at the origin) from positions ``x`` on the
    aisle's axis (``y = 0``), :func:`agv.model.measure`'s ``"d_a"``; shapes (k, 1) to (k, 1)."""
    return model.measure(_on_aisle(x), ["d_a"])


def aisle_range_jacobian(x: ArrayLike) -> NDArray[np.float64]:
    """``d rho / d x`` of :func:`aisle_range`, shape (k, 1, 1)."""
    return model.measurement_jacobian(_on_aisle(x), ["d_a"])[:, :, [_X]]


@dataclass(frozen=True, eq=False)
class LinearRun:
    """One simulated run of a linear system.

    Attributes
    ----------
    t : numpy.ndarray, shape (K + 1,)
        The scenario's grid, s.
    x : numpy.ndarray, shape (K + 1, n)
        The true states at the grid times.
    input_noise : numpy.ndarray, shape (K, m)
        The noise added to the nominal input over each step.
    x0_estimate : numpy.ndarray, shape (n,)
        The initial estimate, drawn from ``N(x0, P0)``.
    measurements : Measurements
        The noisy samples.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    input_noise: NDArray[np.float64]
    x0_estimate: NDArray[np.float64]
    measurements: Measurements


def _grid_steps(scenario: Scenario, times: ArrayLike, what: str) -> NDArray[np.intp]:
    """The grid index of each of ``times``; ValueError if one is not a grid time."""
    times = np.asarray(times, dtype=float)
    steps = np.rint(times / scenario.dt).astype(int)
    if np.any(np.abs(steps * scenario.dt - times) > 1e-9):
        raise ValueError(f"{what} must fall on the grid of {scenario.dt} s")
    return steps


def _nominal_inputs(scenario: Scenario) -> NDArray[np.float64]:
    """The nominal input held over each grid step; ValueError if it changes inside one."""
    _grid_steps(scenario, scenario.inputs.edges(scenario.duration), "the input's edges")
    return scenario.inputs(scenario.grid[:-1])


def simulate_linear(system: LinearSystem, scenario: Scenario, seed: int) -> LinearRun:
    """A run of ``system``: ``x_(k+1) = Phi x_k + Gamma (u_k + w_k)``, ``w_k ~ N(0, Q)``.

    The input is held over each grid step, as in :func:`agv.simulate`, and every sensor
    reads ``C[sensor] x`` plus its white noise at its sample times, which must be grid
    times; so must the edges of the nominal input.

    Parameters
    ----------
    system : LinearSystem
    scenario : Scenario
        Grid, nominal input, ``Q``, sensors, ``x0`` and ``P0``.
    seed : int
        Seed of :func:`numpy.random.default_rng`; the same seed gives the same run.
    """
    rng = np.random.default_rng(seed)
    nominal = _nominal_inputs(scenario)
    phi, gamma = system.transition(scenario.dt)
    noise = rng.multivariate_normal(np.zeros(2), scenario.input_noise_cov, size=scenario.n_steps)
    x0_estimate = rng.multivariate_normal(scenario.x0, scenario.P0)
    states = [scenario.x0]
    for u in nominal + noise:
        states.append(phi @ states[-1] + gamma @ u)
    states = np.array(states)
    samples = {}
    for sensor in scenario.sensors:
        times = sensor.sample_times(scenario.duration)
        exact = states[_grid_steps(scenario, times, "the sample times")] @ system.C[sensor.name]
        noise = rng.normal(0.0, np.sqrt(sensor.variance), times.size)
        samples[sensor.name] = (times, exact + noise)
    return LinearRun(
        t=scenario.grid,
        x=states,
        input_noise=noise,
        x0_estimate=x0_estimate,
        measurements=Measurements.from_samples(samples),
    )


def path_prior(
    system: LinearSystem, scenario: Scenario, x0: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The Gaussian of the whole path ``(x_0, ..., x_K)`` before any sample.

    Every state is a linear function of the initial state and the steps' input noise,
    ``x_k = M_k (x_0, w_0, ..., w_(k-1)) + c_k``, so the stacked path is Gaussian with
    mean ``c`` and covariance ``M Sigma M^T``, ``Sigma = blockdiag(P0, Q, ..., Q)``.

    Returns
    -------
    mean : numpy.ndarray, shape ((K + 1) n,)
    cov : numpy.ndarray, shape ((K + 1) n, (K + 1) n)
    """
    n, m = system.B.shape
    steps = scenario.n_steps
    phi, gamma = system.transition(scenario.dt)
    nominal = _nominal_inputs(scenario)
    maps = np.zeros((steps + 1, n, n + m * steps))
    maps[0, :, :n] = np.eye(n)
    means = np.zeros((steps + 1, n))
    means[0] = np.asarray(x0, dtype=float)
    for k in range(steps):
        maps[k + 1] = phi @ maps[k]
        maps[k + 1, :, n + m * k : n + m * (k + 1)] += gamma
        means[k + 1] = phi @ means[k] + gamma @ nominal[k]
    sources = np.zeros((n + m * steps,) * 2)
    sources[:n, :n] = scenario.P0
    for k in range(steps):
        sources[n + m * k : n + m * (k + 1), n + m * k : n + m * (k + 1)] = scenario.input_noise_cov
    stacked = maps.reshape((steps + 1) * n, -1)
    return means.ravel(), stacked @ sources @ stacked.T


def batch_posterior(
    system: LinearSystem,
    scenario: Scenario,
    measurements: Measurements,
    x0: ArrayLike,
    *,
    causal: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Each grid state conditioned on the samples, all at once, with no recursion.

    The path (:func:`path_prior`) and the samples ``z_i = C[s_i] x_(k_i) + v_i`` are one
    Gaussian vector; each state's posterior is that vector conditioned on the samples
    (:func:`agv.conditioning.condition`). Missing (NaN) samples are left out.

    Parameters
    ----------
    system, scenario, measurements
        One run; its samples must fall on the grid.
    x0 : array_like, shape (n,)
        Prior mean of the initial state.
    causal : bool
        ``True``: each state given the samples up to its time (what a filter gives);
        ``False``: given every sample (what a smoother gives).

    Returns
    -------
    mean : numpy.ndarray, shape (K + 1, n)
    cov : numpy.ndarray, shape (K + 1, n, n)
    """
    n = system.state_size
    path_mean, path_cov = path_prior(system, scenario, x0)
    kept = ~np.isnan(measurements.values)
    if measurements.values.ndim != 1:
        raise ValueError("measurements must be one run, not a batch")
    steps = _grid_steps(scenario, measurements.times[kept], "the sample times")
    rows = np.zeros((steps.size, path_mean.size))
    for i, (step, sensor) in enumerate(zip(steps, measurements.sensors[kept], strict=True)):
        rows[i, step * n : (step + 1) * n] = system.C[sensor]
    noise = np.diag([scenario.sensor(name).variance for name in measurements.sensors[kept]])
    joint_mean, joint_cov = linear_joint(path_mean, path_cov, rows, noise)
    values = measurements.values[kept]
    sample_index = path_mean.size + np.arange(steps.size)
    if not causal:  # one conditioning of the whole path on every sample
        mean, cov = condition(joint_mean, joint_cov, sample_index, values)
        blocks = np.arange(scenario.n_steps + 1)
        covs = cov.reshape(blocks.size, n, blocks.size, n)[blocks, :, blocks, :]
        return mean.reshape(-1, n), covs
    means, covs = [], []
    for k in range(scenario.n_steps + 1):
        state = np.arange(k * n, (k + 1) * n)
        keep = np.concatenate([state, sample_index[steps <= k]])
        mean, cov = condition(
            joint_mean[keep], joint_cov[np.ix_(keep, keep)], np.arange(n, keep.size),
            values[steps <= k],
        )  # fmt: skip
        means.append(mean)
        covs.append(cov)
    return np.array(means), np.array(covs)
