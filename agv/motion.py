"""What a run does: reversals of the motion, top speed, and the closed-form straight line.

The functions here read a :class:`agv.simulation.Run` (or plain arrays) and return numbers
that the book quotes: when the signed forward speed ``rp phi_dot cos(psi)`` changes sign,
how fast the vehicle goes, where it ends. Two exact results check the simulator:
:func:`straight_line_motion`, the motion when the vehicle does not steer, and the steering
equation's first integral, ``Ipz (theta_dot + psi_dot) = int tau_psi dt`` (the rear wheel's
yaw rate in space changes only under the steering torque), from :func:`wheel_yaw_rate` and
:func:`input_impulse`.

Crossings are located by linear interpolation between the two samples that straddle them,
so their accuracy is that of the sampling grid's linear interpolant (on the 0.05 s filter
grid, a few milliseconds for the smooth speeds of the report's cases).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from agv import model
from agv.params import VehicleParams
from agv.scenario import InputProfile, Scenario
from agv.simulation import Run


def crossing_times(t: ArrayLike, signal: ArrayLike, level: float = 0.0) -> NDArray[np.float64]:
    """Times at which ``signal`` crosses ``level``, from one side to the other.

    A crossing is a pair of samples on opposite sides of ``level`` with only samples equal
    to ``level`` (if any) between them. With none between, its time is interpolated
    linearly; otherwise it is the time of the first sample equal to ``level``. Touching
    ``level`` and turning back, or starting or ending on it, is not a crossing.

    Parameters
    ----------
    t : array_like, shape (k,)
        Increasing sample times, s.
    signal : array_like, shape (k,)
        Values at those times.
    level : float
        The level crossed.

    Returns
    -------
    numpy.ndarray, shape (m,)
        The crossing times, increasing; empty if there is none.

    Raises
    ------
    ValueError
        If the shapes differ, ``t`` does not increase, or a value is not finite.
    """
    t = np.asarray(t, dtype=float)
    offset = np.asarray(signal, dtype=float) - level
    if t.ndim != 1 or offset.shape != t.shape:
        raise ValueError(f"t and signal must be 1-D of equal length, got {t.shape}, {offset.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(offset))):
        raise ValueError("t and signal must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    off_level = np.flatnonzero(offset != 0)
    before, after = off_level[:-1], off_level[1:]
    changes = np.sign(offset[before]) != np.sign(offset[after])
    before, after = before[changes], after[changes]
    adjacent = after == before + 1
    fraction = offset[before] / (offset[before] - offset[after])
    interpolated = t[before] + fraction * (t[after] - t[before])
    return np.where(adjacent, interpolated, t[np.minimum(before + 1, t.size - 1)])


def reversal_times(
    run_or_t: Run | ArrayLike, speed: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Times at which the direction of travel reverses: sign changes of the signed speed.

    Parameters
    ----------
    run_or_t : Run or array_like, shape (k,)
        A run (its grid and :attr:`Run.speed` are used), or sample times, s.
    speed : array_like, shape (k,), optional
        Signed forward speed at those times, m/s; required with times, not with a run.

    Returns
    -------
    numpy.ndarray, shape (m,)
        Reversal times, s; see :func:`crossing_times`. A vehicle starting from rest and
        driving off in either direction has not reversed.
    """
    if isinstance(run_or_t, Run):
        if speed is not None:
            raise ValueError("speed must not be given with a run")
        return crossing_times(run_or_t.t, run_or_t.speed)
    if speed is None:
        raise ValueError("speed is required when times are given")
    return crossing_times(run_or_t, speed)


def first_reversal(run: Run) -> float | None:
    """The first reversal time of ``run``, s, or ``None`` if the motion never reverses."""
    times = reversal_times(run)
    return float(times[0]) if times.size else None


def top_speed(run: Run) -> tuple[float, float]:
    """The largest absolute signed speed of ``run`` and when it is reached.

    Returns
    -------
    time : float
        When ``|speed|`` is largest (the first such sample), s.
    speed : float
        The signed speed there, m/s: negative if the fastest motion is backwards.
    """
    index = int(np.argmax(np.abs(run.speed)))
    return float(run.t[index]), float(run.speed[index])


@dataclass(frozen=True)
class MotionSummary:
    """The facts of one run that the book compares with the report's claims.

    Attributes
    ----------
    first_reversal : float or None
        First sign change of the signed speed, s (see :func:`reversal_times`).
    reversals : int
        How many times the signed speed changes sign.
    top_speed_time, top_speed : float
        See :func:`top_speed`; s, m/s.
    end : tuple of float
        Final ``(x, y)`` of the front axle midpoint, m.
    psi_min, psi_max : float
        Range of the steering angle, rad.
    psi_quarter_turn : float or None
        First time ``|psi|`` passes pi/2 (the rear wheel across the vehicle), s.
    phi_dot_reverses : bool
        Whether the wheel's spin rate ``phi_dot`` changes sign.
    """

    first_reversal: float | None
    reversals: int
    top_speed_time: float
    top_speed: float
    end: tuple[float, float]
    psi_min: float
    psi_max: float
    psi_quarter_turn: float | None
    phi_dot_reverses: bool


def summarize(run: Run) -> MotionSummary:
    """The :class:`MotionSummary` of ``run``."""
    reversals = reversal_times(run)
    psi = run.x[:, 3]
    quarter_turns = crossing_times(run.t, np.abs(psi), np.pi / 2)
    top_time, top = top_speed(run)
    return MotionSummary(
        first_reversal=float(reversals[0]) if reversals.size else None,
        reversals=int(reversals.size),
        top_speed_time=top_time,
        top_speed=top,
        end=(float(run.x[-1, 0]), float(run.x[-1, 1])),
        psi_min=float(psi.min()),
        psi_max=float(psi.max()),
        psi_quarter_turn=float(quarter_turns[0]) if quarter_turns.size else None,
        phi_dot_reverses=bool(crossing_times(run.t, run.x[:, 5]).size),
    )


def straight_line_motion(
    t: ArrayLike, tau_phi: float, params: VehicleParams | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact motion from rest at the origin with ``psi = 0`` and a constant drive torque.

    With ``psi = psi_dot = 0`` and no steering torque the drive equation reduces to
    ``(a rp^2 + Ipy) phi_ddot = tau_phi`` and the kinematics to ``x' = rp phi_dot``, so

    ``phi_dot(t) = tau_phi t / (a rp^2 + Ipy)``, ``x(t) = rp tau_phi t^2 / (2 (a rp^2 + Ipy))``.

    Parameters
    ----------
    t : array_like
        Times since the start, s.
    tau_phi : float
        Drive torque, N m.
    params : VehicleParams, optional
        The vehicle; the report's forklift by default.

    Returns
    -------
    x : numpy.ndarray
        Position of the front axle midpoint along the heading, m, shaped like ``t``.
    phi_dot : numpy.ndarray
        Spin rate of the rear wheel, rad/s, shaped like ``t``.
    """
    params = VehicleParams() if params is None else params
    t = np.asarray(t, dtype=float)
    inertia = params.a * params.rp**2 + params.Ipy
    phi_dot = tau_phi * t / inertia
    return params.rp * tau_phi * t**2 / (2 * inertia), phi_dot


def chassis_yaw_rate(run: Run) -> NDArray[np.float64]:
    """Yaw rate of the chassis, ``theta_dot = -rp phi_dot sin(psi) / L``, rad/s, on the grid."""
    rates = model.continuous_dynamics(run.x, np.zeros(2), run.scenario.params, run.variant)
    return rates[:, 2]


def wheel_yaw_rate(run: Run) -> NDArray[np.float64]:
    """Yaw rate of the rear wheel in the fixed frame, ``theta_dot + psi_dot``, rad/s.

    The steering equation of motion is ``tau_psi = Ipz d/dt (theta_dot + psi_dot)``, so
    this rate is ``input_impulse(...)[..., 1] / Ipz`` for a run that starts at rest.
    """
    return chassis_yaw_rate(run) + run.x[:, 4]


@dataclass(frozen=True)
class EnergyBalance:
    """The kinetic energy a run gained and the work its torques did, on the grid.

    Attributes
    ----------
    t : numpy.ndarray, shape (k,)
        Times, s.
    gained : numpy.ndarray, shape (k,)
        ``T(t) - T(0)``, the physical kinetic energy of the derived model, J.
    work : numpy.ndarray, shape (k,)
        Work done by the two torques since ``t = 0``, J (integrated with the truth).
    """

    t: NDArray[np.float64]
    gained: NDArray[np.float64]
    work: NDArray[np.float64]

    @property
    def mismatch(self) -> NDArray[np.float64]:
        """``|T(t) - T(0) - W(t)|``, J."""
        return np.abs(self.gained - self.work)

    @property
    def largest_relative(self) -> float:
        """The largest mismatch over the run divided by the largest energy gained."""
        return float(self.mismatch.max() / np.abs(self.gained).max())

    @property
    def final_relative(self) -> float:
        """The mismatch at the end divided by the energy gained at the end."""
        return float(self.mismatch[-1] / abs(self.gained[-1]))


def energy_balance(run: Run) -> EnergyBalance:
    """Kinetic energy gained against the work of the torques, for a run from rest.

    The energy is always the physical one (:func:`agv.model.kinetic_energy`), whichever
    equations made the run, so that the report's printed equations are judged by it.
    """
    energy = model.kinetic_energy(run.x, run.scenario.params)
    return EnergyBalance(t=run.t, gained=energy - energy[0], work=run.work)


def input_impulse(inputs: InputProfile, t: ArrayLike) -> NDArray[np.float64]:
    """Integrals of the nominal torques from 0 to ``t``, exact for the piecewise profile.

    Parameters
    ----------
    inputs : InputProfile
        The nominal torques.
    t : array_like
        Upper limits of integration, s, non-negative.

    Returns
    -------
    numpy.ndarray, shape (*t.shape, 2)
        ``(int tau_phi dt, int tau_psi dt)``, N m s.
    """
    t = np.asarray(t, dtype=float)
    if np.any(t < 0) or not np.all(np.isfinite(t)):
        raise ValueError("t must be finite and non-negative")
    starts = inputs.breakpoints
    ends = np.append(starts[1:], np.inf)
    overlap = np.clip(np.minimum(t[..., None], ends) - starts, 0.0, None)
    return overlap @ inputs.values


# --- The filter's model: one step of f_d against the truth ---


@dataclass(frozen=True)
class LocalErrors:
    """Local errors of a discrete step on a run: each step started from the true state.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Start of each step, s.
    method : {"euler", "rk4"}
        The discrete step.
    held : numpy.ndarray, shape (N, 6)
        ``f_d(x_k, u_k + w_k) - x_{k+1}`` with the nominal input sampled at the step's start
        (:attr:`agv.simulation.Run.u_nominal`) and the step's noise, as the filters hold
        them: discretisation error, and on the steps a profile edge cuts, the error of the
        held input as well.
    pieces : numpy.ndarray, shape (N, 6)
        The same with the step split at the profile's edges and each piece taken with the
        torques the truth felt on it: discretisation error alone.
    cut : numpy.ndarray of bool, shape (N,)
        The steps a profile edge cuts.
    """

    t: NDArray[np.float64]
    method: str
    held: NDArray[np.float64]
    pieces: NDArray[np.float64]
    cut: NDArray[np.bool_]


def local_errors(run: Run, method: model.Method) -> LocalErrors:
    """Start every step of ``run`` from the true state and compare with the truth a step on.

    Parameters
    ----------
    run : Run
        Its true states on the grid, inputs and noise.
    method : {"euler", "rk4"}
        The discrete step :func:`agv.model.discrete_step` to measure.

    Returns
    -------
    LocalErrors
    """
    scenario, grid = run.scenario, run.t
    params, variant = scenario.params, run.variant
    start, end = run.x[:-1], run.x[1:]
    held = model.discrete_step(
        start, run.u_nominal, run.input_noise, scenario.dt, params, method, variant
    )
    cuts, inputs = run.applied_pieces()
    step = np.searchsorted(grid, cuts[:-1], side="right") - 1
    pieces = start.copy()
    # The pieces are in time order, so those of one step are applied one after the other.
    for k, torque, length in zip(step, inputs, np.diff(cuts), strict=True):
        pieces[k] = model.discrete_step(
            pieces[k], torque, np.zeros(2), length, params, method, variant
        )
    return LocalErrors(
        t=grid[:-1],
        method=method,
        held=held - end,
        pieces=pieces - end,
        cut=np.bincount(step, minlength=grid.size - 1) > 1,
    )


def noise_spread(run: Run, method: model.Method = "rk4") -> NDArray[np.float64]:
    """Standard deviations of the state a step on due to the input noise, shape (N, 6).

    ``sqrt(diag(D_k Q D_k^T))`` with ``D_k = d f_d / d w`` of the step ``method`` at the
    true state, the held nominal input and the step's noise: the first-order spread that
    one step of noise ``w_k ~ N(0, Q)``, held over the step, gives the state.
    """
    scenario = run.scenario
    _, D = model.step_jacobians(
        run.x[:-1],
        run.u_nominal,
        run.input_noise,
        scenario.dt,
        scenario.params,
        method,
        run.variant,
    )
    covariance = D @ scenario.input_noise_cov @ np.swapaxes(D, -1, -2)
    return np.sqrt(np.diagonal(covariance, axis1=-2, axis2=-1))


def one_step_cloud(
    scenario: Scenario,
    x: ArrayLike,
    u: ArrayLike,
    samples: int,
    seed: int,
    *,
    variant: model.Variant = "derived",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where one step of held input noise takes the vehicle, drawn and integrated exactly.

    Draws ``samples`` noises ``w ~ N(0, Q)`` and integrates the equations of motion over
    one step ``dt`` from ``x`` with the torques ``u + w`` held, all draws at once in one
    :func:`scipy.integrate.solve_ivp` call (DOP853, tolerances 1e-11).

    Parameters
    ----------
    scenario : Scenario
        Gives ``Q``, ``dt`` and the vehicle.
    x : array_like, shape (6,)
        The state at the step's start.
    u : array_like, shape (2,)
        The nominal torques over the step, N m.
    samples : int
        How many draws.
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    variant : {"derived", "report"}
        Equations of motion.

    Returns
    -------
    w : numpy.ndarray, shape (samples, 2)
        The noises drawn.
    x_next : numpy.ndarray, shape (samples, 6)
        The states a step on.
    """
    rng = np.random.default_rng(seed)
    w = rng.multivariate_normal(np.zeros(2), scenario.input_noise_cov, size=samples)
    torques = np.asarray(u, dtype=float) + w
    start = np.broadcast_to(np.asarray(x, dtype=float), (samples, 6))

    def rhs(_t: float, flat: NDArray[np.float64]) -> NDArray[np.float64]:
        states = flat.reshape(samples, 6)
        return model.continuous_dynamics(states, torques, scenario.params, variant).ravel()

    solution = solve_ivp(
        rhs, (0.0, scenario.dt), start.ravel(), method="DOP853", rtol=1e-11, atol=1e-11
    )
    if not solution.success:
        raise RuntimeError(f"integration failed: {solution.message}")
    return w, solution.y[:, -1].reshape(samples, 6)
