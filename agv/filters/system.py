"""What the filters need of a model and of a scenario; the AGV, and a linear model for checks.

A filter needs, of a model (:class:`System`), for states stacked along a leading axis
(runs of a batch, sigma points):

* ``flow(x, u, h)``: the state after ``h`` seconds with the inputs ``u`` held;
* ``flow_jacobians(x, u, h)``: the same with ``dx_next/dx`` and ``dx_next/du``;
* ``measure(x, sensors)`` and ``measurement_jacobian(x, sensors)``;
* which states and which sensors are angles, whose differences are wrapped.

Of a scenario (:class:`FilterScenario`) it needs the grid, the nominal inputs as a
piecewise-constant profile with its breakpoints, the input-noise covariance, the sensors'
names and variances, the initial covariance and a name; :class:`agv.scenario.Scenario` is
one, and a second model brings its own. Only when no system is given does a filter build
the AGV's, :class:`AgvSystem`, from the scenario's ``params``.

:class:`AgvSystem` is the forklift, with the discretisation and the report's slips as
settings; :class:`LinearSystem` is a linear time-invariant system with the same interface,
on which the filters must reproduce the Kalman filter exactly (the tests use it).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache, cached_property
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from agv import model
from agv.params import VehicleParams

#: The report's two slips in its EKF listing that :class:`AgvSystem` can reproduce:
#: ``"psi_dot"``, the encoder's measurement function returns the steering rate where it
#: measures the steering angle (check 2); ``"ipy"``, the steering equation has ``I_Py``
#: where it should have ``I_Pz`` (check 3).
SLIPS = ("psi_dot", "ipy")


class System(Protocol):
    """What a filter needs of a model; see the module's docstring."""

    state_size: int
    noise_size: int
    angle_states: tuple[int, ...]
    angle_sensors: frozenset[str]

    def flow(self, x: NDArray, u: NDArray, h: float) -> NDArray: ...

    def flow_jacobians(
        self, x: NDArray, u: NDArray, h: float
    ) -> tuple[NDArray, NDArray, NDArray]: ...

    def measure(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray: ...

    def measurement_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray: ...

    def measure_and_jacobian(
        self, x: NDArray, sensors: tuple[str, ...]
    ) -> tuple[NDArray, NDArray]: ...


@runtime_checkable
class InputSchedule(Protocol):
    """Piecewise-constant nominal inputs: ``schedule(t)`` holds from each breakpoint on
    (:class:`agv.scenario.InputProfile` is one)."""

    @property
    def breakpoints(self) -> NDArray[np.float64]:
        """Strictly increasing times, s, starting at 0."""
        ...

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """The inputs at time(s) ``t``, shape ``(*t.shape, m)``."""
        ...


class SensorSpec(Protocol):
    """What a filter reads of a sensor (:class:`agv.scenario.Sensor` is one)."""

    @property
    def name(self) -> str: ...

    @property
    def variance(self) -> float: ...


@runtime_checkable
class FilterScenario(Protocol):
    """What a filter reads of a scenario; see the module's docstring.

    Attributes
    ----------
    name : str
    grid : numpy.ndarray, shape (K + 1,)
        Increasing times from 0, s: where each step's input noise is drawn and where the
        result is reported.
    inputs : InputSchedule
        The nominal inputs, ``m`` of them.
    input_noise_cov : numpy.ndarray, shape (m, m)
        The covariance of the noise added to the inputs, held over each grid step.
    sensors : sequence of SensorSpec
        Names (those of the measurements) and noise variances.
    P0 : numpy.ndarray, shape (n, n)
        The default initial covariance.
    """

    @property
    def name(self) -> str: ...

    @property
    def grid(self) -> NDArray[np.float64]: ...

    @property
    def inputs(self) -> InputSchedule: ...

    @property
    def input_noise_cov(self) -> NDArray[np.float64]: ...

    @property
    def sensors(self) -> Sequence[SensorSpec]: ...

    @property
    def P0(self) -> NDArray[np.float64]: ...


def check_slips(slips: Collection[str]) -> frozenset[str]:
    """The slips as a set; ValueError for an unknown one."""
    if isinstance(slips, str):
        raise TypeError("slips must be a collection of names, not a single string")
    chosen = frozenset(slips)
    unknown = sorted(chosen - set(SLIPS))
    if unknown:
        raise ValueError(f"slips must be among {SLIPS}, got {unknown}")
    return chosen


@dataclass(frozen=True)
class AgvSystem:
    """The forklift as the filters see it.

    Parameters
    ----------
    params : VehicleParams
        The vehicle.
    method : {"rk4", "euler"}
        How one prediction interval is integrated: one classical Runge-Kutta step, or one
        forward-Euler step (the report's choice).
    variant : {"derived", "report"}
        Equations of motion derived in :mod:`agv.symbolic`, or the report's printed ones.
    slips : collection of str
        Which of the report's EKF-listing slips (:data:`SLIPS`) to reproduce.
    """

    params: VehicleParams = field(default_factory=VehicleParams)
    method: model.Method = "rk4"
    variant: model.Variant = "derived"
    slips: frozenset[str] = frozenset()

    state_size = 6
    noise_size = 2
    angle_states = model.ANGLE_STATES
    angle_sensors = frozenset({"psi"})

    def __post_init__(self) -> None:
        model.check_method(self.method)
        object.__setattr__(self, "slips", check_slips(self.slips))
        # Dynamics and Sensors check the parameters and the variant.
        object.__setattr__(
            self, "_dynamics", model.Dynamics(self.params, self.variant, "ipy" in self.slips)
        )
        object.__setattr__(self, "_sensors", model.Sensors("psi_dot" in self.slips))

    def flow(self, x: NDArray, u: NDArray, h: float) -> NDArray:
        """States after ``h`` seconds, shape (N, 6)."""
        return self._dynamics.step(x, u, h, self.method)

    def flow_jacobians(self, x: NDArray, u: NDArray, h: float) -> tuple[NDArray, NDArray, NDArray]:
        """States after ``h`` seconds and the Jacobians in the state and in the torques."""
        return self._dynamics.step_jacobians(x, u, h, self.method)

    def measure(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray:
        """Outputs of ``sensors``, shape (N, len(sensors))."""
        return self._sensors.outputs(x)[:, _columns(sensors)]

    def measurement_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray:
        """Rows of ``H`` for ``sensors``, shape (N, len(sensors), 6)."""
        return self.measure_and_jacobian(x, sensors)[1]

    def measure_and_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> tuple[NDArray, NDArray]:
        """:meth:`measure` and :meth:`measurement_jacobian` in one evaluation."""
        outputs, rows = self._sensors.outputs_and_rows(x)
        columns = _columns(sensors)
        return outputs[:, columns], rows[:, columns]


@cache
def _columns(sensors: tuple[str, ...]) -> list[int]:
    return [model.SENSOR_NAMES.index(name) for name in sensors]


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """``x' = A x + B u`` observed through ``z = C[sensor] x``, with no angles.

    The flow over ``h`` seconds is exact: ``expm(A h) x + int_0^h expm(A s) ds B u``, so
    that splitting an interval into pieces changes nothing, as for the truth.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    C : mapping of str to array_like of shape (n,)
        The row of each sensor, by sensor name.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: Mapping[str, NDArray[np.float64]]

    angle_states = ()
    angle_sensors = frozenset()

    def __post_init__(self) -> None:
        A = np.array(self.A, dtype=float)
        B = np.array(self.B, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be square, got shape {A.shape}")
        if B.ndim != 2 or B.shape[0] != A.shape[0]:
            raise ValueError(f"B must have shape ({A.shape[0]}, m), got {B.shape}")
        rows = {name: np.array(row, dtype=float) for name, row in self.C.items()}
        for name, row in rows.items():
            if row.shape != (A.shape[0],):
                raise ValueError(f"C[{name!r}] must have shape ({A.shape[0]},), got {row.shape}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", rows)

    @property
    def state_size(self) -> int:
        return self.A.shape[0]

    @property
    def noise_size(self) -> int:
        return self.B.shape[1]

    @cached_property
    def _discretised(self) -> dict[float, tuple[NDArray, NDArray]]:
        return {}

    def transition(self, h: float) -> tuple[NDArray, NDArray]:
        """``(Phi, Gamma)`` with ``x_next = Phi x + Gamma u`` over ``h`` seconds."""
        if h not in self._discretised:
            n, m = self.B.shape
            block = np.zeros((n + m, n + m))
            block[:n, :n] = self.A
            block[:n, n:] = self.B
            exponential = expm(block * h)
            self._discretised[h] = (exponential[:n, :n], exponential[:n, n:])
        return self._discretised[h]

    def flow(self, x: NDArray, u: NDArray, h: float) -> NDArray:
        phi, gamma = self.transition(h)
        return x @ phi.T + u @ gamma.T

    def flow_jacobians(self, x: NDArray, u: NDArray, h: float) -> tuple[NDArray, NDArray, NDArray]:
        phi, gamma = self.transition(h)
        count = x.shape[0]
        return (
            self.flow(x, u, h),
            np.broadcast_to(phi, (count, *phi.shape)),
            np.broadcast_to(gamma, (count, *gamma.shape)),
        )

    def measurement_matrix(self, sensors: tuple[str, ...]) -> NDArray:
        """The rows of the named sensors, shape (len(sensors), n)."""
        try:
            return np.array([self.C[name] for name in sensors]).reshape(len(sensors), -1)
        except KeyError as error:
            raise ValueError(f"the linear system has no sensor {error.args[0]!r}") from None

    def measure(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray:
        return x @ self.measurement_matrix(sensors).T

    def measurement_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray:
        rows = self.measurement_matrix(sensors)
        return np.broadcast_to(rows, (x.shape[0], *rows.shape))

    def measure_and_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> tuple[NDArray, NDArray]:
        return self.measure(x, sensors), self.measurement_jacobian(x, sensors)
