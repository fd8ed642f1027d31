"""Two identities of the filters: a batch is its runs, and exact timing on the grid is tick.

* A batch of five runs, filtered and smoothed in one call, equals the five runs filtered
  and smoothed one by one, to 1e-12: states absolute, covariances relative to the largest
  entry of the *filtered* covariance at that time. The two take different code (a single
  state goes through the generated ``math`` programs, a stack through the ``numpy`` ones),
  so they differ by round-off. The smoother's covariance ``P^s = P + G (P^s_+ - P^-_+) G^T``
  is a difference of terms of the size of the filtered ``P``; in the first seconds it is
  about 5000 times smaller than they are (2e-2 against 5e-6), so a round-off in the last
  digits of those terms is 1e-11 of its own size (measured: 1.4e-11), while measured
  against the filtered ``P`` both passes agree to 4e-14. The UKF's covariances
  are held to 1e-11 instead: they are sums of products of sigma-point deviations
  ``X_i - m``, where the points sit about 11 m from the origin and spread about 1e-3 m
  late in the run, so each deviation carries a relative round-off of about
  ``eps |x| / sigma = 2.2e-16 * 11 / 1e-3 = 2.4e-12``, and two code paths that differ in
  the last bit of the points differ by that much (measured: 3.3e-12; the states agree to
  1.3e-13).
* When every sample time and every edge of the nominal input lies on the 0.05 s grid,
  exact timing has nothing to do that tick timing does not: the two give the same
  estimates. On the case study (a 0.08 s encoder, a pulse starting at 0.58 s) they differ.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

import agv
from agv import filters
from agv.scenario import InputProfile, Scenario, Sensor
from agv.simulation import Batch, simulate_batch

RUNS = 5
TOLERANCE = 1e-12
#: Relative tolerance of the covariances of each filter (see the module's docstring).
COVARIANCE_TOLERANCE = {"ekf": 1e-12, "ukf": 1e-11}


def assert_same(
    x: NDArray,
    P: NDArray,
    x_ref: NDArray,
    P_ref: NDArray,
    P_scale: NDArray | None = None,
    relative: float = TOLERANCE,
) -> None:
    """States to TOLERANCE, each covariance to ``relative`` times the largest entry of
    ``P_scale`` at its time (by default ``P_ref``)."""
    assert x.shape == x_ref.shape
    assert P.shape == P_ref.shape
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=TOLERANCE)
    scale = np.abs(P_ref if P_scale is None else P_scale).max(axis=(-2, -1), keepdims=True)
    assert np.all(np.abs(P - P_ref) <= relative * scale)


@pytest.fixture(scope="module")
def case_runs() -> Batch:
    return simulate_batch(agv.case_study(), range(10, 10 + RUNS), progress=False)


def filter_and_smooth(name: str):
    """``(filter, smoother)`` by name: the EKF with RTS, or the UKF with URTS."""
    if name == "ekf":
        return filters.ekf, filters.rts
    return filters.ukf, filters.urts


@pytest.fixture(scope="module")
def filtered_alone(case_runs):
    """``(name, timing, index) -> `` run ``index`` of ``case_runs`` filtered alone, each
    filtered once for the tests that need it."""
    made = {}

    def filtered(name: str, timing: str, index: int):
        if (name, timing, index) not in made:
            run_filter, _ = filter_and_smooth(name)
            measurements, x0 = case_runs.measurements.run(index), case_runs.x0_estimate[index]
            made[name, timing, index] = run_filter(
                measurements, case_runs.scenario, x0, timing=timing
            )
        return made[name, timing, index]

    return filtered


@pytest.mark.parametrize("name", ["ekf", "ukf"], ids=["ekf+rts", "ukf+urts"])
@pytest.mark.parametrize("timing", ["exact", "tick"])
def test_a_batch_equals_its_runs_one_by_one(case_runs, filtered_alone, name, timing):
    run_filter, smooth = filter_and_smooth(name)
    scenario = case_runs.scenario
    batch, x0 = case_runs.measurements, case_runs.x0_estimate
    filtered = run_filter(batch, scenario, x0, timing=timing)
    smoothed = smooth(filtered)
    assert filtered.x.shape == (RUNS, scenario.grid.size, 6)
    for index in range(RUNS):
        single = filtered_alone(name, timing, index)
        relative = COVARIANCE_TOLERANCE[name]
        assert_same(filtered.x[index], filtered.P[index], single.x, single.P, relative=relative)
        single_smoothed = smooth(single)
        assert_same(
            smoothed.x[index],
            smoothed.P[index],
            single_smoothed.x,
            single_smoothed.P,
            single.P,
            relative,
        )
        # The innovations too: the same samples, used or gated the same way.
        np.testing.assert_array_equal(filtered.events.used[index], single.events.used)
        np.testing.assert_allclose(
            filtered.events.nis[index], single.events.nis, rtol=1e-9, atol=TOLERANCE
        )


def on_grid_scenario() -> Scenario:
    """Sensors with periods that are multiples of 0.05 s and a steering pulse with its
    edges on the 0.05 s grid: 0.6 s and 1.85 s."""
    case = agv.case_study()
    return Scenario(
        name="on-grid",
        description="every sample time and input edge on the 0.05 s grid",
        duration=10.0,
        inputs=InputProfile.pulses(10.0, ((0.6, 1.85, 0.05),)),
        input_noise_cov=case.input_noise_cov,
        sensors=(
            Sensor("phi_dot", 0.1, 9e-4),
            Sensor("psi", 0.15, 4e-4),
            Sensor("x", 0.05, 1e-4),
            Sensor("d_a", 0.2, 1e-4),
        ),
        x0=case.x0,
        P0=case.P0,
    )


@pytest.fixture(scope="module")
def grid_run():
    return agv.simulate(on_grid_scenario(), 7)


@pytest.mark.parametrize("name", ["ekf", "ukf"], ids=["ekf+rts", "ukf+urts"])
@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_exact_timing_equals_tick_timing_when_everything_is_on_the_grid(grid_run, name, method):
    run_filter, smooth = filter_and_smooth(name)
    scenario = grid_run.scenario
    timeline = filters.build_timeline(scenario, grid_run.measurements, "exact")
    assert timeline.times.size == scenario.grid.size  # no event between grid times
    assert np.isin(scenario.inputs.breakpoints, scenario.grid).all()
    results = {
        timing: run_filter(
            grid_run.measurements, scenario, grid_run.x0_estimate, method=method, timing=timing
        )
        for timing in ("exact", "tick")
    }
    assert_same(results["exact"].x, results["exact"].P, results["tick"].x, results["tick"].P)
    exact, tick = smooth(results["exact"]), smooth(results["tick"])
    assert_same(exact.x, exact.P, tick.x, tick.P, results["tick"].P)


@pytest.mark.parametrize("name", ["ekf", "ukf"])
def test_exact_and_tick_timing_differ_on_the_case_study(filtered_alone, name):
    exact, tick = (filtered_alone(name, timing, 0) for timing in ("exact", "tick"))
    assert np.abs(exact.x - tick.x).max() > 1e-3
