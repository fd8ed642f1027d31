"""The package's filters against ones assembled from filterpy.

On the case study in the report's tick timing the package's EKF must agree on the grid
with filterpy's ``ExtendedKalmanFilter``: the package's filter walks its own event
timeline with the input noise carried in an augmented eight-state vector; the peer
(``benchmarks/peers.py``) is filterpy's six-state EKF with ``Q_k = D Q D^T``, given the
package's public f, F, D, h and H, on a schedule built here from the run alone. Equal
estimates mean the timeline, the augmentation, the stacked updates, the angle wrapping
and the Joseph form are all what the report's scheme says they are. The same holds with
the report's two slips, for a batch, and with the augmented state in exact timing, on an
exact schedule also built here from the sample times and the input's edges alone; and
the RTS smoother agrees with filterpy's ``rts_smoother`` in tick timing. The UKF must
agree in the same way with filterpy's ``UnscentedKalmanFilter``
(``MerweScaledSigmaPoints``, the augmented state, sigma points through
``agv.model.discrete_step`` one by one), in both timings.

Tolerances: the state to 1e-9 (absolute, in m, rad, rad/s; the positions reach about
11 m), each covariance to 1e-9 of its largest entry. The filters differ in round-off
only (filterpy inverts S and does not symmetrise); the measured differences are at most
6e-14 for the states and 5e-13 of the covariances' size.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import peers
import pytest
from filterpy.kalman import rts_smoother
from numpy.typing import NDArray

import agv
from agv import model
from agv.filters import PLAIN, FilterResult, ekf, rts, ukf
from agv.simulation import Run

TOLERANCE = 1e-9
Array = NDArray[np.float64]
METHODS = ["euler", "rk4"]


@pytest.fixture(scope="module")
def scenario() -> agv.scenario.Scenario:
    return agv.case_study()


@pytest.fixture(scope="module")
def run(simulated) -> Run:
    return simulated.case_study(3)


def tick_steps(run: Run, values: NDArray[np.float64] | None = None) -> list[peers.Step]:
    """The report's schedule on the run's grid, built from the run alone.

    Step ``k`` predicts from ``t_(k-1)`` to ``t_k`` with the nominal torque at ``t_(k-1)``
    (``Run.u_nominal``) and then uses every sample whose time lies in ``(t_(k-1), t_k]``;
    the samples at ``t = 0`` are used at ``t = 0``, before any prediction.
    """
    measurements = run.measurements
    values = measurements.values if values is None else values
    variance = {sensor.name: sensor.variance for sensor in run.scenario.sensors}
    steps = []
    for k, time in enumerate(run.t):
        after = measurements.times > run.t[k - 1] if k else np.ones(len(measurements), bool)
        chosen = np.flatnonzero(after & (measurements.times <= time))
        sensors = tuple(measurements.sensors[chosen].tolist())
        steps.append(
            peers.Step(
                pieces=() if k == 0 else ((float(time - run.t[k - 1]), run.u_nominal[k - 1]),),
                fresh_noise=True,
                sensors=sensors,
                values=values[chosen],
                variances=np.array([variance[name] for name in sensors]),
            )
        )
    return steps


def exact_steps(run: Run) -> list[peers.Step]:
    """The exact-timing schedule, built from the run's sample times and its input's edges.

    An event at every grid time and at every sample time (a sample within 1e-9 s of a grid
    time is at it); the prediction into an event runs from the previous one, cut at the
    edges of the nominal input inside it, each piece with the input at its start; a grid
    time starts a step's fresh noise; each event uses the samples at its time.
    """
    scenario, measurements, grid = run.scenario, run.measurements, run.t
    nearest = grid[np.abs(measurements.times[:, None] - grid).argmin(axis=1)]
    times = np.where(np.abs(measurements.times - nearest) <= 1e-9, nearest, measurements.times)
    edges = scenario.inputs.breakpoints
    variance = {sensor.name: sensor.variance for sensor in scenario.sensors}
    steps, previous = [], None
    for time in np.union1d(grid, times):
        pieces = ()
        if previous is not None:
            cuts = [previous, *edges[(edges > previous) & (edges < time)], time]
            pieces = tuple((float(b - a), scenario.inputs(a)) for a, b in itertools.pairwise(cuts))
        chosen = np.flatnonzero(times == time)
        sensors = tuple(measurements.sensors[chosen].tolist())
        steps.append(
            peers.Step(
                pieces=pieces,
                fresh_noise=bool(np.isin(time, grid)),
                sensors=sensors,
                values=measurements.values[chosen],
                variances=np.array([variance[name] for name in sensors]),
            )
        )
        previous = time
    return steps


def assert_equal_on_grid(
    x: NDArray[np.float64], P: NDArray[np.float64], means: NDArray, covariances: NDArray
) -> None:
    """The estimates agree: states to TOLERANCE, covariances to TOLERANCE of their size."""
    assert x.shape == means.shape
    assert P.shape == covariances.shape
    np.testing.assert_allclose(x, means, rtol=0, atol=TOLERANCE)
    scale = np.abs(covariances).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(P - covariances) <= TOLERANCE * scale)


def package_ekf(run: Run, **settings) -> FilterResult:
    return ekf(
        run.measurements,
        run.scenario,
        run.x0_estimate,
        timing="tick",
        gate=None,
        **settings,
        components=1,
    )


def test_the_schedule_uses_every_sample_once(run):
    steps = tick_steps(run)
    assert len(steps) == run.t.size
    assert sum(len(step.sensors) for step in steps) == len(run.measurements)
    # The 0.08 s encoder's samples wait for the next grid time: at 0.1 s the step has
    # the encoder's 0.08 s sample beside the gyroscope's and the lidar's at 0.1 s.
    assert sorted(steps[2].sensors) == sorted(("psi", "phi_dot", "x", "d_a"))


def filterpy_rts(
    run: Run,
    peer: peers.PeerModel,
    means: Array,
    covariances: Array,
    jacobians: Array,
    noises: Array,
) -> tuple[Array, Array]:
    """filterpy's ``rts_smoother`` of the six-state peer's tick-timing run.

    filterpy's smoother is the linear one: it predicts the mean as ``F_k x_k``. The EKF's
    prediction is the model's, ``f(x_k) = F_k x_k + b_k``; in the coordinates
    ``y_k = x_k - c_k`` with ``c_0 = 0``, ``c_(k+1) = f(x_k) - F_k (x_k - c_k)`` it is
    ``F_k y_k`` exactly, so the smoother runs on ``y`` and ``c`` is added back.
    """
    offsets = np.zeros_like(means)
    for k in range(1, len(means)):
        step = run.t[k] - run.t[k - 1]
        predicted = peer.step(means[k - 1], run.u_nominal[k - 1], np.zeros(2), step)
        offsets[k] = predicted - jacobians[k] @ (means[k - 1] - offsets[k - 1])
    smoothed, smoothed_cov, _, _ = rts_smoother(
        means - offsets, covariances, jacobians[1:], noises[1:]
    )
    return smoothed + offsets, smoothed_cov


@pytest.mark.parametrize("method", METHODS)
def test_ekf_and_rts_equal_filterpy_in_tick_timing(run, method):
    """The filter, and the RTS smoother against filterpy's ``rts_smoother``: the states to
    TOLERANCE, the smoothed covariances to TOLERANCE of the largest entry of the filtered
    one at the same time (the smoothed ``P`` is a difference of terms of that size: see
    tests/test_filter_batches_and_timing.py)."""
    scenario = run.scenario
    result = package_ekf(run, method=method)
    peer = peers.package_model(scenario.params, method)
    means, covariances, jacobians, noises = peers.filterpy_ekf(
        tick_steps(run),
        run.x0_estimate,
        scenario.P0,
        scenario.input_noise_cov,
        peer,
        augmented=False,
        transitions=True,
    )
    assert_equal_on_grid(result.x, result.P, means, covariances)
    smoothed = rts(result)
    smoothed_mean, smoothed_cov = filterpy_rts(run, peer, means, covariances, jacobians, noises)
    np.testing.assert_allclose(smoothed.x, smoothed_mean, rtol=0, atol=TOLERANCE)
    scale = np.abs(covariances).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(smoothed.P - smoothed_cov) <= TOLERANCE * scale)
    assert np.abs(smoothed.x - result.x).max() > 0.1  # the smoother moved the estimate


def slipped_model(params: agv.VehicleParams, method: model.Method) -> peers.PeerModel:
    """The report's EKF listing: ``Ipy`` for ``Ipz`` in its steering equation, and the
    encoder's ``h`` returning ``psi_dot`` (state 4) where it measures ``psi``."""
    dynamics = model.Dynamics(params, "report", ipy_slip=True)

    def step(x: Array, u: Array, w: Array, h: float) -> Array:
        return dynamics.step(x[None], (u + w)[None], h, method)[0]

    def transition(x: Array, u: Array, w: Array, h: float) -> tuple[Array, Array, Array]:
        x_next, F, D = dynamics.step_jacobians(x[None], (u + w)[None], h, method)
        return x_next[0], F[0], D[0]

    def measure(x: Array, sensors: Sequence[str]) -> Array:
        return np.array(
            [x[4] if name == "psi" else model.measure(x, [name])[0] for name in sensors]
        )

    def measurement_jacobian(x: Array, sensors: Sequence[str]) -> Array:
        rows = [
            np.eye(6)[4] if name == "psi" else model.measurement_jacobian(x, [name])[0]
            for name in sensors
        ]
        return np.array(rows)

    return peers.PeerModel(step, transition, measure, measurement_jacobian)


@pytest.mark.parametrize("method", METHODS)
def test_ekf_with_the_reports_slips_equals_filterpy(run, method):
    scenario = run.scenario
    result = package_ekf(run, method=method, variant="report", slips=("psi_dot", "ipy"))
    means, covariances = peers.filterpy_ekf(
        tick_steps(run),
        run.x0_estimate,
        scenario.P0,
        scenario.input_noise_cov,
        slipped_model(scenario.params, method),
        augmented=False,
    )
    assert_equal_on_grid(result.x, result.P, means, covariances)
    # The slips matter: without them the report's equations give another estimate.
    plain = package_ekf(run, method=method, variant="report")
    assert np.abs(plain.x - result.x).max() > 1e-2


def test_ekf_of_a_batch_equals_filterpy_run_by_run(scenario, run, simulated):
    other = simulated.case_study(4)
    batch = agv.measurements.Measurements.stack([run.measurements, other.measurements])
    x0 = np.stack([run.x0_estimate, other.x0_estimate])
    result = ekf(batch, scenario, x0, timing="tick", gate=None, components=1)
    for index, single in enumerate((run, other)):
        means, covariances = peers.filterpy_ekf(
            tick_steps(single, batch.values[index]),
            x0[index],
            scenario.P0,
            scenario.input_noise_cov,
            peers.package_model(scenario.params, "rk4"),
            augmented=False,
        )
        assert_equal_on_grid(result.x[index], result.P[index], means, covariances)


def test_ekf_equals_filterpy_with_the_augmented_state_in_exact_timing(scenario, run):
    # The steps are built here from the samples and the input's edges (exact_steps), not
    # taken from the package's timeline: equal estimates at every event check the
    # timeline and the filtering over it, with the step's noise in an eight-state
    # filterpy EKF (the benchmark's peer).
    result = ekf(run.measurements, scenario, run.x0_estimate, gate=None, components=1)
    steps = exact_steps(run)
    assert len(steps) > run.t.size
    assert any(len(step.pieces) > 1 for step in steps)  # an edge inside an interval
    means, covariances = peers.filterpy_ekf(
        steps,
        run.x0_estimate,
        scenario.P0,
        scenario.input_noise_cov,
        peers.package_model(scenario.params, "rk4"),
        augmented=True,
    )
    events = result.events
    assert_equal_on_grid(events.filtered_mean, events.filtered_cov, means, covariances)


def test_the_hand_typed_model_equals_the_package(scenario):
    # The benchmark's plain-numpy equations of motion, typed from the book's equations,
    # against the ones generated from the symbolic derivation.
    assert peers.hand_model_error(scenario.params) < 1e-12


@pytest.mark.parametrize("timing", ["tick", "exact"])
def test_ukf_equals_filterpy(run, timing):
    scenario = run.scenario
    result = ukf(run.measurements, scenario, run.x0_estimate, timing=timing, **PLAIN)
    steps = tick_steps(run) if timing == "tick" else exact_steps(run)
    means, covariances = peers.filterpy_ukf(
        steps,
        run.x0_estimate,
        scenario.P0,
        scenario.input_noise_cov,
        peers.package_model(scenario.params, "rk4"),
    )
    events = result.events
    assert_equal_on_grid(events.filtered_mean, events.filtered_cov, means, covariances)
