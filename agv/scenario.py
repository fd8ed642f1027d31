"""The report's scenarios: sensors, nominal inputs, noise levels and initial conditions.

A :class:`Scenario` is plain data: what the vehicle is asked to do (the nominal torques, an
:class:`InputProfile`), how noisy the torques really are, which sensors sample it and how
often, and where it starts. :mod:`agv.simulation` turns one into a run; the filters read the
same object for their models of the process and the sensors.

Times that are multiples of a period (sensor sample times, the filter grid) are built by
:func:`multiples`, which rounds ``k * period`` to 12 decimals, so that the same instant
reached from two periods is the same float: ``0.4`` is the 8th sample of a 0.05 s sensor
and the 5th of a 0.08 s one, and both give exactly ``0.4``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import finite_array, positive, real
from agv.model import SENSOR_NAMES
from agv.params import VehicleParams

#: Relative tolerance when deciding that a duration is a whole number of periods.
TIME_TOLERANCE = 1e-9
_DECIMALS = 12


def multiples(period: float, duration: float) -> NDArray[np.float64]:
    """Times ``k * period`` for ``k = 0, 1, ...`` while they do not exceed ``duration``.

    Each time is computed from its integer ``k`` (never by accumulation) and rounded to 12
    decimals, so that equal instants from different periods compare equal.

    Parameters
    ----------
    period : float
        Spacing, s; positive.
    duration : float
        Last admissible time, s; a time up to ``duration + 1e-9`` counts as inside.

    Returns
    -------
    numpy.ndarray
        The times, shape (n,), read-only.
    """
    count = math.floor((duration + TIME_TOLERANCE) / period)
    times = np.round(np.arange(count + 1) * period, _DECIMALS)
    times.setflags(write=False)
    return times


def _frozen_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    array = finite_array(value, name, shape)
    array.setflags(write=False)
    return array


def _check_symmetric(matrix: NDArray[np.float64], name: str) -> None:
    scale = max(float(np.max(np.abs(matrix))), 1.0)
    if not np.allclose(matrix, matrix.T, rtol=0.0, atol=1e-12 * scale):
        raise ValueError(f"{name} must be symmetric")


@dataclass(frozen=True)
class Sensor:
    """A sensor sampled periodically from ``t = 0`` with additive white Gaussian noise.

    Parameters
    ----------
    name : str
        What it measures, one of :data:`agv.model.SENSOR_NAMES`.
    period : float
        Sampling period, s.
    variance : float
        Variance of the additive measurement noise, in the squared unit of the quantity.

    Raises
    ------
    ValueError
        If the name is unknown or the period or variance is not finite and positive.
    """

    name: str
    period: float
    variance: float

    def __post_init__(self) -> None:
        if self.name not in SENSOR_NAMES:
            raise ValueError(f"name must be one of {SENSOR_NAMES}, got {self.name!r}")
        object.__setattr__(self, "period", positive(self.period, "period"))
        object.__setattr__(self, "variance", positive(self.variance, "variance"))

    def sample_times(self, duration: float) -> NDArray[np.float64]:
        """Sample times ``k * period`` in ``[0, duration]``, s; see :func:`multiples`."""
        return multiples(self.period, real(duration, "duration"))


@dataclass(frozen=True, eq=False)
class InputProfile:
    """Piecewise-constant nominal inputs with exact edges: the AGV's ``(tau_phi, tau_psi)``,
    or any ``m`` inputs of another model.

    The value ``values[i]`` holds on ``[breakpoints[i], breakpoints[i + 1])`` and the last
    one from ``breakpoints[-1]`` on. The edges need not lie on any sampling grid: the
    report's steering pulse starts at 0.58 s.

    Parameters
    ----------
    breakpoints : array_like, shape (n,)
        Strictly increasing times, s, starting at 0.
    values : array_like, shape (n, m)
        The inputs from each breakpoint on (for the AGV the torques, N m), ``m >= 1``.

    Raises
    ------
    ValueError
        If the shapes do not match, the breakpoints do not start at 0 or do not increase,
        or a value is not finite.
    """

    breakpoints: NDArray[np.float64]
    values: NDArray[np.float64]

    def __post_init__(self) -> None:
        breakpoints = np.array(self.breakpoints, dtype=float)
        if breakpoints.ndim != 1 or breakpoints.size == 0:
            raise ValueError("breakpoints must be a non-empty 1-D array")
        breakpoints = _frozen_array(breakpoints, "breakpoints", breakpoints.shape)
        if breakpoints[0] != 0.0:
            raise ValueError(f"breakpoints must start at 0, got {breakpoints[0]}")
        if np.any(np.diff(breakpoints) <= 0):
            raise ValueError("breakpoints must be strictly increasing")
        shape = np.shape(self.values)
        if len(shape) != 2 or shape[1] < 1:
            raise ValueError(f"values must have shape ({breakpoints.size}, m), got {shape}")
        values = _frozen_array(self.values, "values", (breakpoints.size, shape[1]))
        object.__setattr__(self, "breakpoints", breakpoints)
        object.__setattr__(self, "values", values)

    @property
    def size(self) -> int:
        """``m``, the number of inputs."""
        return self.values.shape[1]

    @classmethod
    def pulses(
        cls,
        tau_phi: float = 10.0,
        tau_psi_pulses: Sequence[tuple[float, float, float]] = ((0.58, 1.84, 0.05),),
    ) -> InputProfile:
        """A constant drive torque and a sum of rectangular steering pulses.

        Parameters
        ----------
        tau_phi : float
            Drive torque, N m, constant from ``t = 0``.
        tau_psi_pulses : sequence of (start, end, amplitude)
            Each pulse adds ``amplitude`` N m to the steering torque on ``[start, end)``;
            overlapping pulses add up (the report's "superposition of square waves").

        Returns
        -------
        InputProfile
        """
        pulses = [_pulse(item) for item in tau_psi_pulses]
        edges = sorted({0.0, *(start for start, _, _ in pulses), *(end for _, end, _ in pulses)})
        values = [
            (tau_phi, sum(amp for start, end, amp in pulses if start <= edge < end))
            for edge in edges
        ]
        return cls(np.array(edges), np.array(values, dtype=float))

    def edges(self, duration: float) -> NDArray[np.float64]:
        """The breakpoints in ``[0, duration]``, s."""
        return self.breakpoints[self.breakpoints <= duration]

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """Nominal inputs at time(s) ``t`` (>= 0), shape ``(*t.shape, m)``."""
        t = np.asarray(t, dtype=float)
        if np.any(t < 0) or not np.all(np.isfinite(t)):
            raise ValueError("t must be finite and non-negative")
        index = np.searchsorted(self.breakpoints, t, side="right") - 1
        return self.values[index]


def _pulse(item: tuple[float, float, float]) -> tuple[float, float, float]:
    if len(item) != 3:
        raise ValueError(f"tau_psi_pulses entries must be (start, end, amplitude), got {item}")
    start = real(item[0], "tau_psi_pulses start")
    end = real(item[1], "tau_psi_pulses end")
    if not 0 <= start < end:
        raise ValueError(f"tau_psi_pulses needs 0 <= start < end, got ({start}, {end})")
    return start, end, real(item[2], "tau_psi_pulses amplitude")


@dataclass(frozen=True, eq=False)
class Scenario:
    """One experiment: inputs, noise, sensors, initial condition and vehicle.

    Parameters
    ----------
    name : str
        Short identifier.
    description : str
        What the case shows, in a sentence or two.
    duration : float
        Length of the run, s; a whole number of filter steps :attr:`dt`.
    inputs : InputProfile
        Nominal torques.
    input_noise_cov : array_like, shape (m, m)
        Covariance of the white noise added to the inputs (for the AGV the two torques,
        N^2 m^2), held over each filter step; symmetric positive semi-definite (zero for
        no noise).
    sensors : tuple of Sensor
        The sensors, each name at most once.
    x0 : array_like, shape (6,)
        True initial state, in the order of :data:`agv.model.STATE_NAMES`.
    P0 : array_like, shape (6, 6)
        Covariance of the initial estimate's error; symmetric positive definite.
    params : VehicleParams
        The vehicle.

    Raises
    ------
    TypeError, ValueError
        If a field has the wrong type, shape or value; the message names the field.
    """

    name: str
    description: str
    duration: float
    inputs: InputProfile
    input_noise_cov: NDArray[np.float64]
    sensors: tuple[Sensor, ...]
    x0: NDArray[np.float64]
    P0: NDArray[np.float64]
    params: VehicleParams = field(default_factory=VehicleParams)

    def __post_init__(self) -> None:
        for name in ("name", "description"):
            if not isinstance(getattr(self, name), str):
                raise TypeError(f"{name} must be a string")
        object.__setattr__(self, "duration", positive(self.duration, "duration"))
        if not isinstance(self.inputs, InputProfile):
            raise TypeError("inputs must be an InputProfile")
        object.__setattr__(self, "sensors", _sensors(self.sensors))
        object.__setattr__(
            self, "input_noise_cov", _covariance(self.input_noise_cov, self.inputs.size)
        )
        object.__setattr__(self, "x0", _frozen_array(self.x0, "x0", (6,)))
        object.__setattr__(self, "P0", _initial_covariance(self.P0))
        if not isinstance(self.params, VehicleParams):
            raise TypeError("params must be a VehicleParams")
        steps = self.duration / self.dt
        if abs(steps - round(steps)) > TIME_TOLERANCE * max(steps, 1.0):
            raise ValueError(
                f"duration must be a whole number of steps dt={self.dt}, got {self.duration}"
            )

    @property
    def dt(self) -> float:
        """Filter step, s: the shortest sensor period (the report's 0.05 s)."""
        return min(sensor.period for sensor in self.sensors)

    @property
    def n_steps(self) -> int:
        """Number of filter steps in the run."""
        return round(self.duration / self.dt)

    @property
    def grid(self) -> NDArray[np.float64]:
        """Filter grid ``k * dt`` for ``k = 0, ..., n_steps``, s."""
        return multiples(self.dt, self.n_steps * self.dt)

    @property
    def sensor_names(self) -> tuple[str, ...]:
        """Names of the sensors, in the scenario's order."""
        return tuple(sensor.name for sensor in self.sensors)

    def sensor(self, name: str) -> Sensor:
        """The sensor called ``name``; ``KeyError`` if there is none."""
        for sensor in self.sensors:
            if sensor.name == name:
                return sensor
        raise KeyError(name)


def _sensors(sensors: object) -> tuple[Sensor, ...]:
    if not isinstance(sensors, Sequence) or not all(isinstance(s, Sensor) for s in sensors):
        raise TypeError("sensors must be a sequence of Sensor")
    if not sensors:
        raise ValueError("sensors must not be empty")
    names = [sensor.name for sensor in sensors]
    if len(set(names)) != len(names):
        raise ValueError(f"sensors must have distinct names, got {names}")
    return tuple(sensors)


def _covariance(value: ArrayLike, inputs: int) -> NDArray[np.float64]:
    matrix = _frozen_array(value, "input_noise_cov", (inputs, inputs))
    _check_symmetric(matrix, "input_noise_cov")
    scale = max(float(np.max(np.abs(matrix))), np.finfo(float).tiny)
    if np.min(np.linalg.eigvalsh(matrix)) < -1e-12 * scale:
        raise ValueError("input_noise_cov must be positive semi-definite")
    return matrix


def _initial_covariance(value: ArrayLike) -> NDArray[np.float64]:
    matrix = _frozen_array(value, "P0", (6, 6))
    _check_symmetric(matrix, "P0")
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError as error:
        raise ValueError("P0 must be positive definite") from error
    return matrix


# The report's cases --------------------------------------------------------------------

#: Standard deviations of the initial estimate's error (the report's ``dev_mat``):
#: 0.05 m on x, y; pi/18 rad (10 degrees) on theta, psi; 0.05 rad/s on psi_dot, phi_dot.
INITIAL_STD = (0.05, 0.05, math.pi / 18, math.pi / 18, 0.05, 0.05)
#: The report's duration, s.
DURATION = 30.0
#: The report's steering pulse and counter-steer, (start s, end s, amplitude N m).
STEER = (0.58, 1.84, 0.05)
COUNTER_STEER = (14.3, 16.0, -0.05)


def report_sensors() -> tuple[Sensor, ...]:
    """The report's four sensors: gyroscope, encoder and the lidar's two readings."""
    return (
        Sensor("phi_dot", 0.1, 9e-4),
        Sensor("psi", 0.08, 4e-4),
        Sensor("x", 0.05, 1e-4),
        Sensor("d_a", 0.05, 1e-4),
    )


def _report_scenario(
    name: str, description: str, inputs: InputProfile, input_noise_cov: ArrayLike
) -> Scenario:
    return Scenario(
        name=name,
        description=description,
        duration=DURATION,
        inputs=inputs,
        input_noise_cov=input_noise_cov,
        sensors=report_sensors(),
        x0=np.zeros(6),
        P0=np.diag(np.square(INITIAL_STD)),
    )


def case_study() -> Scenario:
    """The report's case study for estimation, 30 s.

    ``tau_phi = 10`` N m throughout; ``tau_psi = 0.05`` N m on [0.58, 1.84) s and 0
    elsewhere; white input noise of covariance ``diag(3.6e-3, 1e-6)`` N^2 m^2, which is
    also the filters' process noise; the vehicle starts at rest at the origin.
    """
    return _report_scenario(
        "case-study",
        "The estimation case: after picking up a load the AGV drives around a shelf to the "
        "next one. The report says the path runs from (0, 0) to (6.75, 4.81) m, the front "
        "axle leads for the first 11.45 s, then the motion reverses, and the speed stays "
        "under 3 m/s.",
        InputProfile.pulses(10.0, (STEER,)),
        np.diag([3.6e-3, 1e-6]),
    )


def validation_cases() -> tuple[Scenario, Scenario, Scenario]:
    """The report's three validation runs, with known inputs and no input noise, 30 s."""
    no_noise = np.zeros((2, 2))
    return (
        _report_scenario(
            "straight",
            "tau_phi = 10 N m, tau_psi = 0: with no steering the vehicle drives in a straight "
            "line under a constant drive torque (the report leaves out the steering "
            "disturbance, to which the motion is very sensitive).",
            InputProfile.pulses(10.0, ()),
            no_noise,
        ),
        _report_scenario(
            "steer",
            "tau_phi = 10 N m; tau_psi = +0.05 N m on [0.58, 1.84) s, -0.05 N m on "
            "[14.3, 16) s, 0 elsewhere. The report: the vehicle reverses its direction of "
            "travel after the first steering action, turns, then goes on roughly straight "
            "thanks to the counter-steer.",
            InputProfile.pulses(10.0, (STEER, COUNTER_STEER)),
            no_noise,
        ),
        _report_scenario(
            "steer-reverse-torque",
            "As 'steer' with tau_phi = -10 N m, which the report uses to show that the "
            "reversal comes from the vehicle's physics, not from the sign of the drive torque.",
            InputProfile.pulses(-10.0, (STEER, COUNTER_STEER)),
            no_noise,
        ),
    )
