"""The truth and the sensor samples of runs of a scenario, one at a time or many at once.

:func:`simulate` makes one run, :func:`simulate_batch` one run per seed of a sequence, and
:func:`simulate_many` a given number of runs from one seed. Each draws the input noise,
integrates the vehicle's equations of motion with :func:`scipy.integrate.solve_ivp`, samples
each sensor at its own times and draws the initial estimate; one run comes back as a
:class:`Run`, many as a :class:`Batch`. A single run is a batch of one: both go through the
same code.

How the truth is made
---------------------
The applied torques are the nominal profile plus white noise ``w_k ~ N(0, Q)`` held constant
over each filter step ``[k dt, (k + 1) dt)``, as a Simulink Random Number block with sample
time ``dt`` would. The nominal profile keeps its exact edges: the steering pulse of the report
starts at 0.58 s, inside a step. The run is cut at every filter-grid time and every edge of
the profile; on each piece the torques are constant, and the solver integrates from its start
to its end, so the state at every grid time is an end point of an integration. A sensor
sample that falls inside a piece (most of the 0.08 s encoder's) is read from the solver's
dense output on that piece, the interpolant that comes with the method (of order 7 for
DOP853), whose error is of the order of the step's own. Asking for it changes none of the
solver's steps, so the truth on the grid does not depend on which sensors watch it, and it
costs a few right-hand-side evaluations on the pieces that need it, where integrating a
side branch to each sample, or cutting the pieces at the samples too, would cost about an
integration each. The work of the torques is integrated along as a seventh state, for
energy checks.

Many runs at once
-----------------
The runs of one scenario share the cuts, the noise grid and the sample times; they differ
only in their noise draws and initial estimates. So their stacked states, ``(runs, 7)``, are
one system: each piece is one :func:`~scipy.integrate.solve_ivp` call whose right-hand side
evaluates :func:`agv.model.continuous_dynamics` on all runs at once. The solver then chooses
one step size for the stack, from the root mean square of every component's scaled error;
since the runs stay close to one another, that is about the step each would take alone, and
each run of a batch equals its single run to well within the tolerances (the tests check
1e-6 m; ``benchmarks/README.md`` gives the measured difference). A run's truth in a batch
therefore depends, at the level of the tolerances, on the other runs in it; the same seeds
give the same batch bit for bit.

Randomness
----------
All draws come from :class:`numpy.random.SeedSequence` ``(seed)``, spawned into independent
streams for the input noise, the initial estimate and each sensor (by its index in
:data:`agv.model.SENSOR_NAMES`), so that the same seed gives the same run bit for bit and
changing one sensor's period leaves the other streams alone. In a batch, each run draws from
its own seed exactly what :func:`simulate` draws from it. :func:`simulate_many` spawns its
runs' seeds from one: run ``i`` has the seed ``SeedSequence(seed).spawn(runs)[i]``, which is
``SeedSequence(seed, spawn_key=(i,))`` for an integer ``seed`` and does not depend on
``runs``.
"""

from __future__ import annotations

import operator
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.sparse
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from tqdm import tqdm

from agv import model
from agv._checks import count, real
from agv.measurements import Measurements
from agv.model import Variant
from agv.params import VehicleParams
from agv.scenario import Scenario

Seed = int | np.random.SeedSequence
#: Where a run starts: ``"fixed"``, the truth at the scenario's ``x0`` and the filters'
#: initial estimate drawn from ``N(x0, P0)`` (the report's experiment); ``"prior"``, the
#: truth drawn from ``N(x0, P0)`` and the estimate at ``x0`` (the Bayesian ensemble, over
#: which the Van Trees bound is a bound). The same seed draws the same point: it is
#: the estimate in one and the truth in the other.
Start = Literal["fixed", "prior"]
STARTS = ("fixed", "prior")

#: Integrator and tolerances of the truth. The pieces between cuts are at most 0.05 s long,
#: which the 8th-order DOP853 covers in one or a few steps; at these tolerances halving both
#: moves the case study's 30 s end position by about 1e-12 m, and the implicit Radau method
#: lands within 1e-10 m of it (``tests/test_simulation.py`` checks both, against 1 mm and
#: 1 um). The work of the torques is integrated with the same tolerances.
INTEGRATOR = "DOP853"
RTOL = 1e-9
ATOL = 1e-9
#: The :func:`scipy.integrate.solve_ivp` methods the simulations accept as ``integrator``.
INTEGRATORS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")

_STREAM_INPUT_NOISE = 0
_STREAM_INITIAL_ESTIMATE = 1
_STREAM_FIRST_SENSOR = 2
#: The integrated state of one run: the vehicle's six and the work of the torques.
_AUGMENTED = 7


@dataclass(frozen=True, eq=False)
class _Simulated:
    """The fields and views that a run and a batch share; see :class:`Run`, :class:`Batch`."""

    scenario: Scenario
    variant: Variant
    integrator: str
    rtol: float
    atol: float
    start: Start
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
        return rp * self.x[..., 5] * np.cos(self.x[..., 3])


@dataclass(frozen=True, eq=False)
class Run(_Simulated):
    """One simulated run: the truth on the filter grid, the inputs and the measurements.

    Attributes
    ----------
    scenario : Scenario
        The scenario simulated.
    variant : {"derived", "report"}
        Which equations of motion made the truth.
    integrator : str
        The solve_ivp method that integrated the truth.
    rtol, atol : float
        The solver tolerances.
    start : {"fixed", "prior"}
        Whether the truth started at the scenario's ``x0`` (and ``x0_estimate`` was drawn)
        or the other way round; see :data:`Start`.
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
        The filters' initial estimate: ``x0 + chol(P0) n`` with ``n`` standard normal, or
        ``x0`` itself when the truth started there (``start="prior"``).
    measurements : Measurements
        Every sensor's noisy samples at its own times.
    true_measurements : Measurements
        The same records without the noise: each sensor's exact reading of the truth at
        its sample times, so that ``measurements`` minus these is the noise the run drew.
    seed : int or numpy.random.SeedSequence
        The seed the run was drawn from.
    """

    seed: Seed


@dataclass(frozen=True, eq=False)
class Batch(_Simulated):
    """Many runs of one scenario: the fields of :class:`Run` with a leading runs axis.

    The runs share the grid, the nominal inputs and the sample times, so those have no runs
    axis. ``batch.run(i)`` is run ``i`` as a :class:`Run`; :attr:`speed` has shape
    (runs, N + 1).

    Attributes
    ----------
    scenario, variant, integrator, rtol, atol
        As for :class:`Run`.
    t : numpy.ndarray, shape (N + 1,)
        Filter grid ``k dt``, s.
    x : numpy.ndarray, shape (runs, N + 1, 6)
        True states on the grid.
    u_nominal : numpy.ndarray, shape (N, 2)
        Nominal inputs at the start of each step, as :attr:`Run.u_nominal`.
    input_noise : numpy.ndarray, shape (runs, N, 2)
        Input noise ``w_k`` of each run, held over step k.
    u_applied : numpy.ndarray, shape (runs, N, 2)
        ``u_nominal + input_noise``.
    work : numpy.ndarray, shape (runs, N + 1)
        Work done by the two torques since ``t = 0``, J.
    x0_estimate : numpy.ndarray, shape (runs, 6)
        Each run's initial estimate for the filters.
    measurements : Measurements
        The noisy samples, a batch: ``values`` of shape (runs, n).
    true_measurements : Measurements
        The same without the noise, a batch.
    seeds : tuple of (int or numpy.random.SeedSequence)
        The seed of each run.
    """

    seeds: tuple[Seed, ...]

    @property
    def runs(self) -> int:
        """The number of runs."""
        return len(self.seeds)

    def run(self, index: int) -> Run:
        """Run ``index`` (from 0; negative counts from the end) as a :class:`Run`.

        Raises
        ------
        TypeError
            If ``index`` is not an integer.
        IndexError
            If ``index`` is not in ``[-runs, runs)``.
        """
        try:
            index = operator.index(index)
        except TypeError as error:
            raise TypeError(f"index must be an integer, got {type(index).__name__}") from error
        if not -self.runs <= index < self.runs:
            raise IndexError(f"index must be in [{-self.runs}, {self.runs}), got {index}")
        return Run(
            scenario=self.scenario,
            seed=self.seeds[index],
            variant=self.variant,
            integrator=self.integrator,
            rtol=self.rtol,
            atol=self.atol,
            start=self.start,
            t=self.t,
            x=self.x[index],
            u_nominal=self.u_nominal,
            input_noise=self.input_noise[index],
            u_applied=self.u_applied[index],
            work=self.work[index],
            x0_estimate=self.x0_estimate[index],
            measurements=self.measurements.run(index),
            true_measurements=self.true_measurements.run(index),
        )


def simulate(
    scenario: Scenario,
    seed: Seed,
    *,
    variant: Variant = "derived",
    rtol: float = RTOL,
    atol: float = ATOL,
    integrator: str = INTEGRATOR,
    start: Start = "fixed",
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
    integrator : str
        A :func:`scipy.integrate.solve_ivp` method (:data:`INTEGRATORS`); DOP853 by default.
    start : {"fixed", "prior"}
        Whether the truth starts at the scenario's ``x0`` and the initial estimate is
        drawn, or the other way round (:data:`Start`).

    Returns
    -------
    Run

    Raises
    ------
    TypeError
        If ``scenario`` is not a Scenario or ``seed`` not an integer or SeedSequence.
    ValueError
        If ``seed`` is negative, ``variant`` or ``integrator`` unknown, or a tolerance not in
        (0, 1).
    RuntimeError
        If the integrator fails.
    """
    _check_seed(seed, "seed")
    batch = simulate_batch(
        scenario,
        (seed,),
        variant=variant,
        rtol=rtol,
        atol=atol,
        integrator=integrator,
        progress=False,
        start=start,
    )
    return batch.run(0)


def simulate_batch(
    scenario: Scenario,
    seeds: Iterable[Seed],
    *,
    variant: Variant = "derived",
    rtol: float = RTOL,
    atol: float = ATOL,
    integrator: str = INTEGRATOR,
    progress: bool = True,
    start: Start = "fixed",
) -> Batch:
    """Simulate one run of ``scenario`` per seed, all integrated as one stacked system.

    Run ``i`` draws exactly what ``simulate(scenario, seeds[i])`` draws, and its truth and
    measurements equal that run's to within the solver tolerances (see the module's
    notes).

    Parameters
    ----------
    scenario : Scenario
        What to simulate.
    seeds : iterable of (int or numpy.random.SeedSequence)
        One seed per run, as :func:`simulate` takes them; at least one.
    variant, rtol, atol, integrator, start
        As for :func:`simulate`.
    progress : bool
        Show a progress bar over the pieces of the integration (tqdm). When true, the
        environment still decides: ``TQDM_DISABLE=1`` turns the bar off.

    Returns
    -------
    Batch

    Raises
    ------
    TypeError
        If ``scenario`` is not a Scenario, ``seeds`` not an iterable or one of them not an
        integer or SeedSequence.
    ValueError
        If ``seeds`` is empty, a seed negative, ``variant`` or ``integrator`` unknown, or a
        tolerance not in (0, 1).
    RuntimeError
        If the integrator fails.
    """
    _check_arguments(scenario, variant, rtol, atol, integrator)
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    seeds = _check_seeds(seeds)
    noise_model = _NoiseModel.of(scenario)
    draws = [noise_model.draw(seed) for seed in seeds]
    input_noise = _frozen(np.stack([draw.input_noise for draw in draws]))
    drawn = np.stack([draw.x0_estimate for draw in draws])
    fixed = np.broadcast_to(scenario.x0, drawn.shape)
    initial, estimate = (fixed, drawn) if start == "fixed" else (drawn, fixed)
    times = _sample_times(scenario)
    on_grid, at_times = _integrate(
        scenario, input_noise, initial, times, variant, integrator, rtol, atol, progress
    )
    measurements, true_measurements = _sample(scenario, times, at_times[..., :6], draws)
    u_nominal = _frozen(scenario.inputs(scenario.grid[:-1]))
    return Batch(
        scenario=scenario,
        seeds=seeds,
        variant=variant,
        integrator=integrator,
        rtol=float(rtol),
        atol=float(atol),
        start=start,
        t=scenario.grid,
        x=_frozen(on_grid[..., :6]),
        u_nominal=u_nominal,
        input_noise=input_noise,
        u_applied=_frozen(u_nominal + input_noise),
        work=_frozen(on_grid[..., 6]),
        x0_estimate=_frozen(estimate),
        measurements=measurements,
        true_measurements=true_measurements,
    )


def simulate_many(
    scenario: Scenario,
    runs: int,
    seed: Seed,
    *,
    variant: Variant = "derived",
    rtol: float = RTOL,
    atol: float = ATOL,
    integrator: str = INTEGRATOR,
    progress: bool = True,
    start: Start = "fixed",
) -> Batch:
    """Simulate ``runs`` runs of ``scenario`` whose seeds are spawned from ``seed``.

    Run ``i`` has the seed ``numpy.random.SeedSequence(seed).spawn(runs)[i]`` (kept in
    ``Batch.seeds``), which does not depend on ``runs``: the first 100 of 1000 runs are the
    100 runs of ``simulate_many(scenario, 100, seed)``, and ``simulate(scenario,
    batch.seeds[i])`` is run ``i`` alone. ``seed`` itself is not advanced.

    Parameters
    ----------
    scenario : Scenario
        What to simulate.
    runs : int
        The number of runs, at least 1.
    seed : int or numpy.random.SeedSequence
        The parent seed (a non-negative integer).
    variant, rtol, atol, integrator, progress
        As for :func:`simulate_batch`.

    Returns
    -------
    Batch

    Raises
    ------
    TypeError
        If ``runs`` is not an integer, or as :func:`simulate_batch`.
    ValueError
        If ``runs`` is below 1, or as :func:`simulate_batch`.
    """
    count(runs, "runs")
    _check_seed(seed, "seed")
    return simulate_batch(
        scenario,
        _seed_sequence(seed).spawn(int(runs)),
        variant=variant,
        rtol=rtol,
        atol=atol,
        integrator=integrator,
        progress=progress,
        start=start,
    )


def _check_arguments(
    scenario: object, variant: object, rtol: object, atol: object, integrator: object
) -> None:
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    model.check_variant(variant)
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not 0 < real(value, name) < 1:
            raise ValueError(f"{name} must be in (0, 1), got {value}")


def _check_seed(seed: object, name: str) -> None:
    if isinstance(seed, np.random.SeedSequence):
        return
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise TypeError(f"{name} must be an int or a SeedSequence, got {type(seed).__name__}")
    if seed < 0:
        raise ValueError(f"{name} must be non-negative, got {seed}")


def _check_seeds(seeds: object) -> tuple[Seed, ...]:
    if isinstance(seeds, str | bytes) or not isinstance(seeds, Iterable):
        raise TypeError(
            f"seeds must be a sequence of seeds, got {type(seeds).__name__} "
            "(simulate takes one seed, simulate_many spawns runs from one)"
        )
    seeds = tuple(seeds)
    if not seeds:
        raise ValueError("seeds must not be empty")
    for index, seed in enumerate(seeds):
        _check_seed(seed, f"seeds[{index}]")
    return seeds


def _seed_sequence(seed: Seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        # A fresh copy, so that spawning here does not advance the caller's sequence.
        return np.random.SeedSequence(
            seed.entropy, spawn_key=seed.spawn_key, pool_size=seed.pool_size
        )
    return np.random.SeedSequence(int(seed))


@dataclass(frozen=True, eq=False)
class _Draws:
    """Every random draw of one run; none depends on the truth, so all come first."""

    input_noise: NDArray[np.float64]
    x0_estimate: NDArray[np.float64]
    sensor_noise: dict[str, NDArray[np.float64]]


@dataclass(frozen=True, eq=False)
class _NoiseModel:
    """What each run's draws need from the scenario, worked out once for all runs."""

    n_steps: int
    input_root: NDArray[np.float64]
    x0: NDArray[np.float64]
    initial_root: NDArray[np.float64]
    sensors: tuple[tuple[str, float, int], ...]

    @classmethod
    def of(cls, scenario: Scenario) -> _NoiseModel:
        """``input_root`` is the symmetric root of Q, ``initial_root`` the Cholesky factor
        of P0, and each sensor comes with its noise's standard deviation and sample count."""
        eigenvalues, eigenvectors = np.linalg.eigh(scenario.input_noise_cov)
        scale = np.diag(np.sqrt(np.clip(eigenvalues, 0.0, None)))
        return cls(
            n_steps=scenario.n_steps,
            input_root=eigenvectors @ scale @ eigenvectors.T,
            x0=scenario.x0,
            initial_root=np.linalg.cholesky(scenario.P0),
            sensors=tuple(
                (s.name, float(np.sqrt(s.variance)), s.sample_times(scenario.duration).size)
                for s in scenario.sensors
            ),
        )

    def draw(self, seed: Seed) -> _Draws:
        """The run's draws, each from its own stream of ``seed``: input noise ``w_k = S n_k``
        held over each step, ``x0 + chol(P0) n``, and each sensor's noise."""
        children = _seed_sequence(seed).spawn(_STREAM_FIRST_SENSOR + len(model.SENSOR_NAMES))
        streams = [np.random.default_rng(child) for child in children]
        noise = streams[_STREAM_INPUT_NOISE].standard_normal(
            (self.n_steps, self.input_root.shape[0])
        )
        draw = streams[_STREAM_INITIAL_ESTIMATE].standard_normal(self.x0.size)
        sensor_noise = {}
        for name, std, size in self.sensors:
            rng = streams[_STREAM_FIRST_SENSOR + model.SENSOR_NAMES.index(name)]
            sensor_noise[name] = std * rng.standard_normal(size)
        return _Draws(
            input_noise=noise @ self.input_root.T,
            x0_estimate=self.x0 + self.initial_root @ draw,
            sensor_noise=sensor_noise,
        )


def _sample_times(scenario: Scenario) -> NDArray[np.float64]:
    """Every sensor's sample times, merged, s."""
    return np.unique(
        np.concatenate([sensor.sample_times(scenario.duration) for sensor in scenario.sensors])
    )


def _sample(
    scenario: Scenario,
    times: NDArray[np.float64],
    states: NDArray[np.float64],
    draws: list[_Draws],
) -> tuple[Measurements, Measurements]:
    """The sensors' readings of the truth ``states`` (runs, len(times), 6) with each run's
    noise, and without it, as batches."""
    exact, noise, layout = [], [], {}
    offset = 0
    for sensor in scenario.sensors:
        sensor_times = sensor.sample_times(scenario.duration)
        at = states[:, np.searchsorted(times, sensor_times)]
        exact.append(model.measure(at, [sensor.name])[..., 0])
        noise.append(np.stack([draw.sensor_noise[sensor.name] for draw in draws]))
        # Each record's position in the concatenation below, carried through from_samples'
        # merge as its value: the merged stream's values are then the order of the records.
        layout[sensor.name] = (sensor_times, np.arange(offset, offset + sensor_times.size))
        offset += sensor_times.size
    merged = Measurements.from_samples(layout)
    order = merged.values.astype(int)
    exact_values = np.concatenate(exact, axis=1)[:, order]
    noisy_values = exact_values + np.concatenate(noise, axis=1)[:, order]
    return (
        Measurements(merged.times, merged.sensors, noisy_values),
        Measurements(merged.times, merged.sensors, exact_values),
    )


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
    input_noise : numpy.ndarray, shape (..., N, 2)
        The noise held over each step; leading axes (runs) are kept.

    Returns
    -------
    cuts : numpy.ndarray, shape (n + 1,)
        The filter grid and the profile's edges, merged, s.
    inputs : numpy.ndarray, shape (..., n, 2)
        ``(tau_phi, tau_psi)`` on ``[cuts[i], cuts[i + 1])``, N m.
    """
    grid = scenario.grid
    cuts = np.unique(np.concatenate([grid, scenario.inputs.edges(grid[-1])]))
    step = np.searchsorted(grid, cuts[:-1], side="right") - 1
    return cuts, scenario.inputs(cuts[:-1]) + input_noise[..., step, :]


def _integrate(
    scenario: Scenario,
    input_noise: NDArray[np.float64],
    initial: NDArray[np.float64],
    times: NDArray[np.float64],
    variant: Variant,
    integrator: str,
    rtol: float,
    atol: float,
    progress: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Integrate the stacked runs from cut to cut: the filter grid and the profile's edges.

    Returns the augmented states ``(x, work)`` of every run on the grid, shape
    (runs, N + 1, 7), and at ``times``, shape (runs, len(times), 7): a cut's state, or the
    dense output of the piece the time falls in.
    """
    cuts, inputs = input_pieces(scenario, input_noise)
    runs, pieces = inputs.shape[:2]
    states = np.empty((cuts.size, runs, _AUGMENTED))
    states[0, :, :6] = initial
    states[0, :, 6] = 0.0
    index = np.searchsorted(cuts, times)
    exact = (index < cuts.size) & (cuts[np.minimum(index, cuts.size - 1)] == times)
    piece_of = np.clip(index - 1, 0, pieces - 1)
    at_times = np.empty((times.size, runs, _AUGMENTED))
    options = _solver_options(integrator, runs)
    # tqdm reads TQDM_DISABLE as the default of `disable`, which an explicit value overrides:
    # pass it only to turn the bar off.
    bar = tqdm(range(pieces), desc="truth", unit="piece", **({} if progress else {"disable": True}))
    for i in bar:
        inside = np.flatnonzero(~exact & (piece_of == i))
        solution = solve_ivp(
            _augmented_dynamics,
            (cuts[i], cuts[i + 1]),
            states[i].ravel(),
            method=integrator,
            rtol=rtol,
            atol=atol,
            args=(inputs[:, i], scenario.params, variant),
            dense_output=inside.size > 0,
            **options,
        )
        if not solution.success:
            raise RuntimeError(f"integration to t={cuts[i + 1]} failed: {solution.message}")
        states[i + 1] = solution.y[:, -1].reshape(runs, _AUGMENTED)
        if inside.size:
            dense = solution.sol(times[inside]).reshape(runs, _AUGMENTED, inside.size)
            at_times[inside] = dense.transpose(2, 0, 1)
    at_times[exact] = states[index[exact]]
    on_grid = states[np.searchsorted(cuts, scenario.grid)]
    return on_grid.transpose(1, 0, 2), at_times.transpose(1, 0, 2)


def _solver_options(integrator: str, runs: int) -> dict[str, Any]:
    """The Jacobian's structure for the implicit methods: one 7 x 7 block per run.

    Without it they would estimate the full Jacobian of the stacked system by finite
    differences, one right-hand side evaluation per state of every run.
    """
    if integrator in ("Radau", "BDF"):
        block = np.ones((_AUGMENTED, _AUGMENTED))
        return {"jac_sparsity": scipy.sparse.kron(scipy.sparse.identity(runs), block).tocsc()}
    if integrator == "LSODA":
        return {"lband": _AUGMENTED - 1, "uband": _AUGMENTED - 1}
    return {}


def _augmented_dynamics(
    _t: float,
    z: NDArray[np.float64],
    u: NDArray[np.float64],
    params: VehicleParams,
    variant: Variant,
) -> NDArray[np.float64]:
    """Right-hand side of the stacked ``(x, work)`` of every run: the dynamics and the
    power of the torques, with ``u`` of shape (runs, 2)."""
    x = z.reshape(-1, _AUGMENTED)[:, :6]
    rates = model.continuous_dynamics(x, u, params, variant)
    return np.concatenate([rates, model.input_power(x, u)[:, None]], axis=1).ravel()


def _frozen(array: NDArray[np.float64]) -> NDArray[np.float64]:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array
