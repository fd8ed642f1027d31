"""A linear-Gaussian case and its exact posterior by batch conditioning, for the tests.

The reference does not recurse. It writes every state as a linear function of the initial
state and of every step's input noise, ``x(t) = M(t) theta + c(t)`` with
``theta = (x_0, w_0, ..., w_(K-1))``, builds that map by exact integration (the matrix
exponential, and the input's integral by quadrature), and conditions the Gaussian prior of
``theta`` on the samples in one batch least-squares (information form) solve.
"""

import numpy as np
from scipy.integrate import quad_vec
from scipy.linalg import expm

from agv.filters import LinearSystem
from agv.measurements import Measurements
from agv.scenario import InputProfile, Scenario, Sensor

SENSORS = ("phi_dot", "psi", "x", "d_a")


def linear_case(seed=0, duration=0.6):
    rng = np.random.default_rng(seed)
    A = 0.8 * rng.normal(size=(6, 6)) - np.eye(6)
    B = rng.normal(size=(6, 2))
    C = {name: rng.normal(size=6) for name in SENSORS}
    scenario = Scenario(
        name="linear",
        description="a linear system for the filters' exactness tests",
        duration=duration,
        # Edges inside grid steps, as the report's pulse at 0.58 s.
        inputs=InputProfile.pulses(1.0, ((0.12, 0.33, 0.5), (0.41, 0.47, -0.3))),
        input_noise_cov=np.array([[0.3, 0.05], [0.05, 0.2]]),
        sensors=(
            Sensor("phi_dot", 0.1, 0.04),
            Sensor("psi", 0.08, 0.01),
            Sensor("x", 0.05, 0.02),
            Sensor("d_a", 0.05, 0.03),
        ),
        x0=np.zeros(6),
        P0=np.diag(rng.uniform(0.2, 1.0, size=6)),
    )
    samples = {}
    for sensor in scenario.sensors:
        times = sensor.sample_times(duration)
        samples[sensor.name] = (times, rng.normal(size=times.size))
    measurements = Measurements.from_samples(samples)
    x0 = rng.normal(size=6)
    return LinearSystem(A, B, C), scenario, measurements, x0


def exact_flow(A, B, h):
    """``(expm(A h), int_0^h expm(A s) ds B)`` with the integral by adaptive quadrature."""
    integral, _ = quad_vec(lambda s: expm(A * s), 0.0, h, epsabs=1e-14, epsrel=1e-13)
    return expm(A * h), integral @ B


def state_maps(system, scenario, times, tick):
    """``M(t), c(t)`` at each of ``times`` (sorted, each a grid time or inside a step)."""
    grid = scenario.grid
    steps = grid.size - 1
    edges = scenario.inputs.breakpoints
    M = np.zeros((6, 6 + 2 * steps))
    M[:, :6] = np.eye(6)
    c = np.zeros(6)
    now = 0.0
    maps = {}
    for target in times:
        while now < target:
            k = min(np.searchsorted(grid, now, side="right") - 1, steps - 1)
            end = min(target, grid[k + 1])
            if not tick:
                inside = edges[(edges > now) & (edges < end)]
                end = inside[0] if inside.size else end
            nominal = scenario.inputs(grid[k] if tick else now)
            phi, gamma = exact_flow(system.A, system.B, end - now)
            noise = np.zeros((6, 6 + 2 * steps))
            noise[:, 6 + 2 * k : 8 + 2 * k] = gamma
            M, c = phi @ M + noise, phi @ c + gamma @ nominal
            now = end
        maps[float(target)] = (M.copy(), c.copy())
    return maps


def use_times(scenario, measurements, tick):
    """When each sample is used: its own time, or the first grid time at or after it."""
    if not tick:
        return measurements.times
    grid = scenario.grid
    return grid[np.searchsorted(grid, measurements.times - 1e-12)]


def parameter_prior_cov(scenario):
    """Prior covariance of ``theta = (x_0, w_0, ..., w_(K-1))``: ``blockdiag(P0, Q, ..., Q)``."""
    steps = scenario.grid.size - 1
    cov = np.zeros((6 + 2 * steps,) * 2)
    cov[:6, :6] = scenario.P0
    for k in range(steps):
        cov[6 + 2 * k : 8 + 2 * k, 6 + 2 * k : 8 + 2 * k] = scenario.input_noise_cov
    return cov


def batch_posterior(system, scenario, measurements, x0, maps, use_time, up_to):
    """Posterior mean and covariance of x at time ``up_to`` (a grid time) given the
    samples used by then; ``up_to=None``: at every grid time given every sample."""
    grid = scenario.grid
    steps = grid.size - 1
    prior_mean = np.concatenate([x0, np.zeros(2 * steps)])
    prior_cov = parameter_prior_cov(scenario)
    variance = {s.name: s.variance for s in scenario.sensors}
    keep = ~np.isnan(measurements.values)
    if up_to is not None:
        keep &= use_time <= up_to + 1e-12
    rows, offsets, noise = [], [], []
    for i in np.flatnonzero(keep):
        M, c = maps[float(use_time[i])]
        row = system.C[measurements.sensors[i]]
        rows.append(row @ M)
        offsets.append(row @ c)
        noise.append(variance[measurements.sensors[i]])
    G = np.array(rows).reshape(-1, prior_mean.size)
    z = measurements.values[keep] - np.array(offsets)
    # Information form: (Sigma^-1 + G^T R^-1 G) theta = Sigma^-1 mu + G^T R^-1 z.
    information = np.linalg.inv(prior_cov) + G.T @ (G / np.array(noise)[:, None])
    cov = np.linalg.inv(information)
    mean = cov @ (np.linalg.solve(prior_cov, prior_mean) + G.T @ (z / np.array(noise)))
    times = grid if up_to is None else [up_to]
    states = [(maps[float(t)][0] @ mean + maps[float(t)][1]) for t in times]
    covs = [maps[float(t)][0] @ cov @ maps[float(t)][0].T for t in times]
    return np.array(states), np.array(covs)


def marginal_log_likelihood(system, scenario, measurements, x0, maps):
    """``log p(z)`` of all samples under the batch model: z ~ N(G mu + g, G Sigma G^T + R)."""
    steps = scenario.grid.size - 1
    mean = np.concatenate([x0, np.zeros(2 * steps)])
    cov = parameter_prior_cov(scenario)
    rows, offsets, noise = [], [], []
    for i in range(len(measurements)):
        M, c = maps[float(measurements.times[i])]
        row = system.C[measurements.sensors[i]]
        rows.append(row @ M)
        offsets.append(row @ c)
        noise.append(scenario.sensor(measurements.sensors[i]).variance)
    G = np.array(rows)
    predicted_cov = G @ cov @ G.T + np.diag(noise)
    residual = measurements.values - G @ mean - np.array(offsets)
    _, log_det = np.linalg.slogdet(predicted_cov)
    quadratic = residual @ np.linalg.solve(predicted_cov, residual)
    return -0.5 * (quadratic + log_det + residual.size * np.log(2 * np.pi))


def prior_ensemble(system, scenario, layout, runs, seed):
    """Runs of the linear case with everything drawn from the filters' own model.

    The parameter ``theta = (x_0, w_0, ..., w_(K-1))`` of each run is drawn from its prior
    (``x_0 ~ N(x0, P0)``, each step's input noise ``~ N(0, Q)``), the states follow from the
    exact maps of :func:`state_maps`, and each sample of ``layout`` (its times and sensors)
    is its sensor's row times the state plus noise of its sensor's variance. A filter that
    starts at ``x0`` with ``P0`` is then the exact posterior of every run.

    Returns
    -------
    truth : numpy.ndarray, shape (runs, K + 1, 6)
        The states at the grid times.
    measurements : Measurements
        A batch of ``runs`` runs on ``layout``'s times and sensors.
    """
    grid = scenario.grid
    maps = state_maps(system, scenario, np.union1d(grid, layout.times), tick=False)
    cov = parameter_prior_cov(scenario)
    rng = np.random.default_rng(seed)
    theta = rng.standard_normal((runs, cov.shape[0])) @ np.linalg.cholesky(cov).T
    theta[:, :6] += scenario.x0

    def states(times):
        return np.stack([theta @ maps[float(t)][0].T + maps[float(t)][1] for t in times], axis=1)

    rows = np.array([system.C[name] for name in layout.sensors])
    std = np.sqrt([scenario.sensor(name).variance for name in layout.sensors])
    values = np.einsum("ij,rij->ri", rows, states(layout.times))
    values += std * rng.standard_normal(values.shape)
    return states(grid), Measurements(layout.times, layout.sensors, values)
