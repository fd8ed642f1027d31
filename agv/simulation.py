"""The truth and the sensor samples of one run of a scenario.

:func:`simulate` draws the input noise, integrates the vehicle's equations of motion with
:func:`scipy.integrate.solve_ivp`, samples each sensor at its own times and draws the
initial estimate, and returns everything in a :class:`Run`.

How the truth is made
---------------------
The applied torques are the nominal profile plus white noise ``w_k ~ N(0, Q)`` held constant
over each filter step ``[k dt, (k + 1) dt)``, as a Simulink Random Number block with sample
time ``dt`` would. The nominal profile keeps its exact edges: the steering pulse of the report
starts at 0.58 s, inside a step. The run is cut at every filter-grid time and every edge of
the profile; on each piece the torques are constant, and the solver integrates from its start
to its end. A sensor sample that falls inside a piece (the 0.08 s encoder's) is reached by a
side branch integrated from the start of that piece. So the state at every grid and sample
time is an end point of an integration, never an interpolation, and the truth does not depend
on which sensors watch it. The work of the torques is integrated along as a seventh state,
for energy checks.

Randomness
----------
All draws come from :class:`numpy.random.SeedSequence` ``(seed)``, spawned into independent
streams for the input noise, the initial estimate and each sensor (by its index in
:data:`agv.model.SENSOR_NAMES`), so that the same seed gives the same run bit for bit and
changing one sensor's period leaves the other streams alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from agv import model
from agv._checks import real
from agv.measurements import Measurements
from agv.params import VehicleParams
from agv.scenario import Scenario

Variant = Literal["derived", "report"]

#: Integrator and tolerances of the truth. The pieces between cuts are at most 0.05 s long,
#: which the 8th-order DOP853 covers in one or a few steps; at these tolerances halving both
#: moves the case study's 30 s end position by about 1e-12 m, and the implicit Radau method
#: lands within 1e-10 m of it (``tests/test_simulation.py`` checks both, against 1 mm and
#: 1 um). The work of the torques is integrated with the same tolerances.
METHOD = "DOP853"
RTOL = 1e-9
ATOL = 1e-9
#: The :func:`scipy.integrate.solve_ivp` methods :func:`simulate` accepts.
METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")

_STREAM_INPUT_NOISE = 0
_STREAM_INITIAL_ESTIMATE = 1
_STREAM_FIRST_SENSOR = 2


@dataclass(frozen=True, eq=False)
class Run:
    """One simulated run: the truth on the filter grid, the inputs and the measurements.

    Attributes
    ----------
    scenario : Scenario
        The scenario simulated.
    seed : int or numpy.random.SeedSequence
        The seed the run was drawn from.
    variant : {"derived", "report"}
        Which equations of motion made the truth.
    method : str
        The solve_ivp method.
    rtol, atol : float
        The solver tolerances.
    t : numpy.ndarray, shape (N + 1,)
        Filter grid ``k dt``, s.
    x : numpy.ndarray, shape (N + 1, 6)
        True states on the grid.
    u_nominal : numpy.ndarray, shape (N, 2)
        Nominal inputs at the start of each step, what the filters hold over the step (as
        in the report). The truth uses the profile's exact edges inside a step instead.
    input_noise : numpy.ndarray, shape (N, 2)
        Input noise ``w_k``, held over step k.
    u_applied : numpy.ndarray, shape (N, 2)
        ``u_nominal + input_noise``; equal to the torques the truth felt over the whole
        step unless a profile edge falls inside it.
    work : numpy.ndarray, shape (N + 1,)
        Work done by the two torques since ``t = 0``, J.
    x0_estimate : numpy.ndarray, shape (6,)
        The filters' initial estimate, ``x0 + chol(P0) n`` with ``n`` standard normal.
    measurements : Measurements
        Every sensor's noisy samples at its own times.
    true_measurements : Measurements
        The same records without the noise: each sensor's exact reading of the truth at
        its sample times, so that ``measurements`` minus these is the noise the run drew.
    """

    scenario: Scenario
    seed: int | np.random.SeedSequence
    variant: Variant
    method: str
    rtol: float
    atol: float
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    u_nominal: NDArray[np.float64]
    input_noise: NDArray[np.float64]
    u_applied: NDArray[np.float64]
    work: NDArray[np.float64]
    x0_estimate: NDArray[np.float64]
    measurements: Measurements
    true_measurements: Measurements

    def applied_pieces(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The torques the truth felt, piece by piece: see :func:`input_pieces`."""
        return input_pieces(self.scenario, self.input_noise)

    @property
    def speed(self) -> NDArray[np.float64]:
        """Signed forward speed of the front axle midpoint, ``rp phi_dot cos(psi)``, m/s."""
        rp = self.scenario.params.rp
        return rp * self.x[:, 5] * np.cos(self.x[:, 3])


def simulate(
    scenario: Scenario,
    seed: int | np.random.SeedSequence,
    *,
    variant: Variant = "derived",
    rtol: float = RTOL,
    atol: float = ATOL,
    method: str = METHOD,
) -> Run:
    """Simulate one run of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        What to simulate.
    seed : int or numpy.random.SeedSequence
        Seed of every random draw of the run (a non-negative integer).
    variant : {"derived", "report"}
        Equations of motion of the truth: the ones derived in :mod:`agv.symbolic`, or the
        report's printed ones.
    rtol, atol : float
        Relative and absolute tolerances of the integrator.
    method : str
        A :func:`scipy.integrate.solve_ivp` method; DOP853 by default.

    Returns
    -------
    Run

    Raises
    ------
    TypeError
        If ``scenario`` is not a Scenario or ``seed`` not an integer or SeedSequence.
    ValueError
        If ``seed`` is negative, ``variant`` or ``method`` unknown, or a tolerance not in
        (0, 1).
    RuntimeError
        If the integrator fails.
    """
    _check_arguments(scenario, seed, variant, rtol, atol, method)
    streams = [
        np.random.default_rng(s)
        for s in _seed_sequence(seed).spawn(_STREAM_FIRST_SENSOR + len(model.SENSOR_NAMES))
    ]
    grid = scenario.grid
    input_noise = _input_noise(scenario, streams[_STREAM_INPUT_NOISE])
    truth = _integrate(scenario, input_noise, variant, method, rtol, atol)
    u_nominal = _frozen(scenario.inputs(grid[:-1]))
    on_grid = truth.at(grid)
    measurements, true_measurements = _sample(scenario, truth, streams)
    draw = streams[_STREAM_INITIAL_ESTIMATE].standard_normal(scenario.x0.size)
    x0_estimate = scenario.x0 + np.linalg.cholesky(scenario.P0) @ draw
    return Run(
        scenario=scenario,
        seed=seed,
        variant=variant,
        method=method,
        rtol=float(rtol),
        atol=float(atol),
        t=grid,
        x=_frozen(on_grid[:, :6]),
        u_nominal=u_nominal,
        input_noise=input_noise,
        u_applied=_frozen(u_nominal + input_noise),
        work=_frozen(on_grid[:, 6]),
        x0_estimate=_frozen(x0_estimate),
        measurements=measurements,
        true_measurements=true_measurements,
    )


def _check_arguments(
    scenario: object, seed: object, variant: object, rtol: object, atol: object, method: object
) -> None:
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    if not isinstance(seed, np.random.SeedSequence):
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise TypeError(f"seed must be an int or a SeedSequence, got {type(seed).__name__}")
        if seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
    model.check_variant(variant)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not 0 < real(value, name) < 1:
            raise ValueError(f"{name} must be in (0, 1), got {value}")


def _seed_sequence(seed: int | np.random.SeedSequence) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        # A fresh copy, so that spawning here does not advance the caller's sequence.
        return np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key)
    return np.random.SeedSequence(int(seed))


def _input_noise(scenario: Scenario, rng: np.random.Generator) -> NDArray[np.float64]:
    """Noise ``w_k = S n_k`` held over each step, with ``S`` the symmetric root of ``Q``."""
    eigenvalues, eigenvectors = np.linalg.eigh(scenario.input_noise_cov)
    root = eigenvectors @ np.diag(np.sqrt(np.clip(eigenvalues, 0.0, None))) @ eigenvectors.T
    noise = rng.standard_normal((scenario.n_steps, 2)) @ root.T
    return _frozen(noise)


@dataclass(frozen=True, eq=False)
class _Truth:
    """The augmented states ``(x, work)`` at the cuts, and the flow between them."""

    params: VehicleParams
    variant: Variant
    method: str
    rtol: float
    atol: float
    cuts: NDArray[np.float64]
    inputs: NDArray[np.float64]
    states: NDArray[np.float64]

    def flow(self, segment: int, end: float) -> NDArray[np.float64]:
        """State at ``end``, integrated from the start of ``segment`` with its inputs."""
        solution = solve_ivp(
            _augmented_dynamics,
            (self.cuts[segment], end),
            self.states[segment],
            method=self.method,
            rtol=self.rtol,
            atol=self.atol,
            args=(self.inputs[segment], self.params, self.variant),
        )
        if not solution.success:
            raise RuntimeError(f"integration to t={end} failed: {solution.message}")
        return solution.y[:, -1]

    def at(self, times: NDArray[np.float64]) -> NDArray[np.float64]:
        """Augmented states at ``times``: a cut's state, or a branch integrated from the
        cut before it, so that the main trajectory does not depend on the sample times."""
        index = np.searchsorted(self.cuts, times)
        exact = (index < self.cuts.size) & (
            self.cuts[np.minimum(index, self.cuts.size - 1)] == times
        )
        result = self.states[np.where(exact, index, 0)].copy()
        segments = np.clip(index - 1, 0, self.inputs.shape[0] - 1)
        for j in np.flatnonzero(~exact):
            result[j] = self.flow(segments[j], times[j])
        return result


def _sample(
    scenario: Scenario, truth: _Truth, streams: list[np.random.Generator]
) -> tuple[Measurements, Measurements]:
    """Each sensor's samples with its own noise stream, and the same without noise."""
    noisy, exact = {}, {}
    for sensor in scenario.sensors:
        times = sensor.sample_times(scenario.duration)
        values = model.measure(truth.at(times)[:, :6], [sensor.name])[:, 0]
        rng = streams[_STREAM_FIRST_SENSOR + model.SENSOR_NAMES.index(sensor.name)]
        noise = np.sqrt(sensor.variance) * rng.standard_normal(times.size)
        noisy[sensor.name] = (times, values + noise)
        exact[sensor.name] = (times, values)
    return Measurements.from_samples(noisy), Measurements.from_samples(exact)


def input_pieces(
    scenario: Scenario, input_noise: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The torques the truth feels: constant pieces between the grid and the profile edges.

    The nominal profile with its exact edges plus the input noise held over each filter
    step; equal to :attr:`Run.u_applied` except on the steps that a profile edge cuts.

    Parameters
    ----------
    scenario : Scenario
        Gives the grid and the nominal profile.
    input_noise : numpy.ndarray, shape (N, 2)
        The noise held over each step.

    Returns
    -------
    cuts : numpy.ndarray, shape (n + 1,)
        The filter grid and the profile's edges, merged, s.
    inputs : numpy.ndarray, shape (n, 2)
        ``(tau_phi, tau_psi)`` on ``[cuts[i], cuts[i + 1])``, N m.
    """
    grid = scenario.grid
    cuts = np.unique(np.concatenate([grid, scenario.inputs.edges(grid[-1])]))
    step = np.searchsorted(grid, cuts[:-1], side="right") - 1
    return cuts, scenario.inputs(cuts[:-1]) + input_noise[step]


def _integrate(
    scenario: Scenario,
    input_noise: NDArray[np.float64],
    variant: Variant,
    method: str,
    rtol: float,
    atol: float,
) -> _Truth:
    """Integrate the truth from cut to cut: the filter grid and the profile's edges."""
    cuts, inputs = input_pieces(scenario, input_noise)
    states = np.empty((cuts.size, 7))
    truth = _Truth(scenario.params, variant, method, rtol, atol, cuts, inputs, states)
    truth.states[0] = np.append(scenario.x0, 0.0)
    for i in range(inputs.shape[0]):
        truth.states[i + 1] = truth.flow(i, cuts[i + 1])
    return truth


def _augmented_dynamics(
    _t: float,
    z: NDArray[np.float64],
    u: NDArray[np.float64],
    params: VehicleParams,
    variant: Variant,
) -> NDArray[np.float64]:
    """Right-hand side of ``(x, work)``: the dynamics and the power of the torques."""
    x = z[:6]
    return np.append(model.continuous_dynamics(x, u, params, variant), model.input_power(x, u))


def _frozen(array: NDArray[np.float64]) -> NDArray[np.float64]:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array
