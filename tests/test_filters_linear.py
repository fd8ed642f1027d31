"""On a linear-Gaussian model every estimator is exact: checked against batch conditioning.

The reference here does not recurse. It writes every state as a linear function of the
initial state and of every step's input noise, ``x(t) = M(t) theta + c(t)`` with
``theta = (x_0, w_0, ..., w_(K-1))``, builds that map by exact integration (the matrix
exponential, and the input's integral by quadrature), and conditions the Gaussian prior of
``theta`` on the samples in one batch least-squares (information form) solve. The filtered
estimate at a grid time is the posterior given the samples up to it; the smoothed one the
posterior given all. The EKF and the UKF must equal the first, the RTS and unscented RTS
smoothers the second, to 1e-9.
"""

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from agv import filters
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


def batch_posterior(system, scenario, measurements, x0, maps, use_time, up_to):
    """Posterior mean and covariance of x at time ``up_to`` (a grid time) given the
    samples used by then; ``up_to=None``: at every grid time given every sample."""
    grid = scenario.grid
    steps = grid.size - 1
    prior_mean = np.concatenate([x0, np.zeros(2 * steps)])
    prior_cov = np.zeros((prior_mean.size,) * 2)
    prior_cov[:6, :6] = scenario.P0
    for k in range(steps):
        prior_cov[6 + 2 * k : 8 + 2 * k, 6 + 2 * k : 8 + 2 * k] = scenario.input_noise_cov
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


@pytest.fixture(scope="module", params=["exact", "tick"])
def case(request):
    system, scenario, measurements, x0 = linear_case()
    timing = request.param
    tick = timing == "tick"
    use_time = use_times(scenario, measurements, tick)
    maps = state_maps(system, scenario, np.union1d(scenario.grid, use_time), tick)
    reference = (system, scenario, measurements, x0, maps, use_time)
    filtered = [batch_posterior(*reference, t) for t in scenario.grid]
    return {
        "timing": timing,
        "args": (measurements, scenario, x0),
        "system": system,
        "filtered": (
            np.concatenate([f[0] for f in filtered]),
            np.concatenate([f[1] for f in filtered]),
        ),
        "smoothed": batch_posterior(*reference, None),
    }


def run(case, estimator):
    options = {"timing": case["timing"], "gate": None, "system": case["system"]}
    return estimator(*case["args"], **options)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_filters_equal_the_batch_posterior_given_the_past(case, estimator):
    result = run(case, estimator)
    mean, cov = case["filtered"]
    np.testing.assert_allclose(result.x, mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.P, cov, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize(
    ("estimator", "smoother"),
    [(filters.ekf, filters.rts), (filters.ukf, filters.urts)],
    ids=["rts", "urts"],
)
def test_smoothers_equal_the_batch_posterior_given_everything(case, estimator, smoother):
    result = smoother(run(case, estimator))
    mean, cov = case["smoothed"]
    np.testing.assert_allclose(result.x, mean, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.P, cov, rtol=1e-9, atol=1e-10)


def test_the_reference_is_not_trivial(case):
    """The samples move the estimate: filtered and smoothed differ, and both from the prior."""
    filtered, smoothed = case["filtered"][0], case["smoothed"][0]
    assert np.max(np.abs(filtered - smoothed)) > 0.05
    assert np.min(np.linalg.eigvalsh(case["filtered"][1][-1])) > 0


@pytest.fixture(scope="module")
def exact_maps():
    system, scenario, measurements, _ = linear_case()
    use_time = use_times(scenario, measurements, tick=False)
    return state_maps(system, scenario, np.union1d(scenario.grid, use_time), tick=False)


@pytest.mark.parametrize("estimator", [filters.ekf, filters.ukf], ids=["ekf", "ukf"])
def test_a_sample_missing_in_one_run_of_a_batch_is_skipped_in_that_run_only(estimator, exact_maps):
    system, scenario, measurements, x0 = linear_case()
    values = np.stack([measurements.values, measurements.values + 0.1])
    values[0, [3, 10, 11]] = np.nan  # missing in run 0 only
    batch = Measurements(measurements.times, measurements.sensors, values)
    result = estimator(batch, scenario, np.stack([x0, -x0]), gate=None, system=system)
    for r, start in enumerate((x0, -x0)):
        reference = (system, scenario, batch.run(r), start, exact_maps, measurements.times)
        mean, cov = batch_posterior(*reference, scenario.grid[-1])
        np.testing.assert_allclose(result.x[r, -1], mean[0], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(result.P[r, -1], cov[0], rtol=1e-9, atol=1e-10)
    # The missing samples show as unused, with no innovation, in run 0 only.
    assert result.events.dof[0].sum() == result.events.dof[1].sum() - 3
    assert np.isnan(
        result.events.innovation[0][result.events.used[1] & ~result.events.used[0]]
    ).all()
