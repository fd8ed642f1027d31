"""A second model for the same filters: a unicycle driven by its odometry, ranged to beacons.

The state is the pose ``(x, y, theta)`` (m, m, rad) in the beacons' frame, optionally
followed by constant calibration states. The known input over each odometry interval is
``u = (v, omega)``: the speed and turn rate the odometry reports (its distance and heading
increments divided by the interval), held constant; the filters add their input noise to
it, so that a noise held over an interval is the odometry's error there.

The odometry's turn rate may itself be miscalibrated: the vehicle turns at
``omega_e = (1 + k) omega + b``, with a scale error ``k`` and a bias ``b``, rad/s. With
``u`` constant the motion is an arc, and its flow over ``h`` seconds is exact:

    x' = x + v h sinc(a) cos(theta + a),   y' = y + v h sinc(a) sin(theta + a),
    theta' = theta + omega_e h,            a = omega_e h / 2,  sinc(a) = sin(a) / a,

so that splitting an interval into pieces changes nothing. A range to beacon ``j`` at
``(b_x, b_y)`` reads

    z_j = s * sqrt((x - b_x)^2 + (y - b_y)^2) + c_j + noise,

with a scale ``s`` and biases ``c_j``. Each calibration is either known (numbers learnt
beforehand) or a constant state of the filter, after the pose: the ranges' by
``range_calibration`` (:data:`RANGE_CALIBRATIONS`: ``"scale"`` adds ``s``, ``"bias"`` one
bias shared by every beacon, ``"biases"`` one per beacon, in the order of ``beacons``), then
the turn rate's by ``turn_calibration`` (:data:`TURN_CALIBRATIONS`: ``"bias"`` adds ``b``,
``"bias and scale"`` adds ``b`` and ``k``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from agv._checks import finite_array, positive, real

RangeCalibration = Literal["none", "scale", "bias", "biases"]
TurnCalibration = Literal["none", "bias", "bias and scale"]
#: Which range calibrations can be states of the filter.
RANGE_CALIBRATIONS = ("none", "scale", "bias", "biases")
#: Which turn-rate calibrations can be states of the filter.
TURN_CALIBRATIONS = ("none", "bias", "bias and scale")
#: The pose's states, in order.
POSE_NAMES = ("x", "y", "theta")
#: Below this |a| = |omega h / 2| the flow's sinc and its derivative use their series.
_SERIES_BELOW = 1e-2


def sinc(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sin(a) / a``, 1 at ``a = 0``."""
    return sinc_and_derivative(a)[0]


def sinc_derivative(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``d/da sin(a) / a = (cos(a) - sin(a) / a) / a``."""
    return sinc_and_derivative(a)[1]


def sinc_and_derivative(a: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``sin(a) / a`` and its derivative from one sine and one cosine (the filters call the
    flow some ten thousand times a run). Near 0, where the closed forms cancel, their series:
    ``1 - a^2/6 + a^4/120 - a^6/5040`` and ``-a/3 + a^3/30 - a^5/840``, whose next terms are
    below 1e-18 there."""
    a = np.asarray(a, dtype=float)
    small = np.abs(a) < _SERIES_BELOW
    safe = np.where(small, 1.0, a)
    sine = np.sin(safe) / safe
    a2 = a * a
    value = np.where(small, 1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 / 5040.0)), sine)
    closed = (np.cos(safe) - sine) / safe
    derivative = np.where(small, a * (-1.0 / 3.0 + a2 * (1.0 / 30.0 - a2 / 840.0)), closed)
    return value, derivative


@dataclass(frozen=True, eq=False)
class UnicycleRanges:
    """A unicycle driven by odometry, with ranges to beacons at known places.

    Parameters
    ----------
    beacons : mapping of str to (float, float)
        Each range sensor's name and its beacon's position ``(x, y)``, m.
    range_scale : float
        The known scale ``s`` of every range, used unless it is a state.
    range_biases : mapping of str to float, optional
        The known bias ``c_j`` of each beacon's ranges, m (0 for any not given), used
        unless they are states.
    range_calibration : {"none", "scale", "bias", "biases"}
        Which range calibration the filter estimates.
    turn_bias, turn_scale : float
        The known ``b``, rad/s, and ``k`` of the odometry's turn rate, used unless they
        are states.
    turn_calibration : {"none", "bias", "bias and scale"}
        Which turn-rate calibration the filter estimates.

    Raises
    ------
    TypeError, ValueError
        For a beacon that is not two finite numbers, a non-positive scale, a bias of a
        sensor that is not a beacon, or an unknown calibration.
    """

    beacons: Mapping[str, tuple[float, float]]
    range_scale: float = 1.0
    range_biases: Mapping[str, float] = field(default_factory=dict)
    range_calibration: RangeCalibration = "none"
    turn_bias: float = 0.0
    turn_scale: float = 0.0
    turn_calibration: TurnCalibration = "none"

    noise_size = 2
    angle_states = (2,)
    angle_sensors = frozenset()

    def __post_init__(self) -> None:
        if not isinstance(self.beacons, Mapping) or not self.beacons:
            raise TypeError("beacons must be a non-empty mapping of sensor name to (x, y)")
        positions = {
            str(name): tuple(finite_array(place, f"beacons[{name!r}]", (2,)))
            for name, place in self.beacons.items()
        }
        object.__setattr__(self, "beacons", positions)
        object.__setattr__(self, "range_scale", positive(self.range_scale, "range_scale"))
        unknown = sorted(set(self.range_biases) - set(positions))
        if unknown:
            raise ValueError(f"range_biases names sensors that are not beacons: {unknown}")
        biases = {
            name: real(self.range_biases.get(name, 0.0), "range_biases") for name in positions
        }
        object.__setattr__(self, "range_biases", biases)
        object.__setattr__(self, "turn_bias", real(self.turn_bias, "turn_bias"))
        object.__setattr__(self, "turn_scale", real(self.turn_scale, "turn_scale"))
        for name, allowed in (
            ("range_calibration", RANGE_CALIBRATIONS),
            ("turn_calibration", TURN_CALIBRATIONS),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")

    @property
    def sensor_names(self) -> tuple[str, ...]:
        """The range sensors, in the order of ``beacons``."""
        return tuple(self.beacons)

    @cached_property
    def range_state_names(self) -> tuple[str, ...]:
        """Names of the range calibration's states, after the pose."""
        return {
            "none": (),
            "scale": ("range scale",),
            "bias": ("range bias",),
            "biases": tuple(f"bias {name}" for name in self.beacons),
        }[self.range_calibration]

    @cached_property
    def turn_state_names(self) -> tuple[str, ...]:
        """Names of the turn-rate calibration's states, after the range calibration's."""
        return {"none": (), "bias": ("turn bias",), "bias and scale": ("turn bias", "turn scale")}[
            self.turn_calibration
        ]

    # Cached: the filters ask for these at every step (the model is frozen).
    @cached_property
    def state_names(self) -> tuple[str, ...]:
        return (*POSE_NAMES, *self.range_state_names, *self.turn_state_names)

    @cached_property
    def state_size(self) -> int:
        return len(self.state_names)

    @cached_property
    def _first_turn_state(self) -> int:
        return len(POSE_NAMES) + len(self.range_state_names)

    def calibration_values(self) -> NDArray[np.float64]:
        """The known calibrations in the order of the calibration states (a start for them)."""
        biases = list(self.range_biases.values())
        ranges = {
            "none": [],
            "scale": [self.range_scale],
            "bias": [float(np.mean(biases))],
            "biases": biases,
        }[self.range_calibration]
        turns = [self.turn_bias, self.turn_scale][: len(self.turn_state_names)]
        return np.array([*ranges, *turns], dtype=float)

    # The motion ---------------------------------------------------------------------------

    def flow(self, x: NDArray, u: NDArray, h: float) -> NDArray:
        """States after ``h`` seconds of the inputs ``u = (v, omega)`` held, shape (N, n)."""
        return self._arc(x, u, h)[0]

    def flow_jacobians(self, x: NDArray, u: NDArray, h: float) -> tuple[NDArray, NDArray, NDArray]:
        """States after ``h`` seconds, ``d x'/d x`` (N, n, n) and ``d x'/d u`` (N, n, 2)."""
        x_next, (omega, gain, theta_mid, length, s, ds) = self._arc(x, u, h)
        count, n = x_next.shape
        cos, sin = np.cos(theta_mid), np.sin(theta_mid)
        F = np.zeros((count, n, n))
        F[:, np.arange(n), np.arange(n)] = 1.0
        F[:, 0, 2] = -length * s * sin
        F[:, 1, 2] = length * s * cos
        # In the speed, and in the turn rate the vehicle follows, omega_e: through
        # a = omega_e h / 2, in the sinc and in the arc's mid heading.
        turn = np.empty((count, 3))
        turn[:, 0] = length * (ds * cos - s * sin) * h / 2
        turn[:, 1] = length * (ds * sin + s * cos) * h / 2
        turn[:, 2] = h
        D = np.zeros((count, n, 2))
        D[:, 0, 0] = h * s * cos
        D[:, 1, 0] = h * s * sin
        D[:, :3, 1] = gain[:, None] * turn
        # omega_e = (1 + k) omega + b: d/db is d/d omega_e, d/dk is omega times it.
        first = self._first_turn_state
        if self.turn_calibration != "none":
            F[:, :3, first] = turn
        if self.turn_calibration == "bias and scale":
            F[:, :3, first + 1] = omega[:, None] * turn
        return x_next, F, D

    def _turn(self, x: NDArray) -> tuple[NDArray, NDArray]:
        """The turn rate's bias ``b`` and gain ``1 + k`` of each state, shapes (N,)."""
        first = self._first_turn_state
        count = x.shape[0]
        bias = x[:, first] if self.turn_calibration != "none" else np.full(count, self.turn_bias)
        if self.turn_calibration == "bias and scale":
            return bias, 1.0 + x[:, first + 1]
        return bias, np.full(count, 1.0 + self.turn_scale)

    def _arc(self, x: NDArray, u: NDArray, h: float):
        x = np.asarray(x, dtype=float)
        u = np.broadcast_to(np.asarray(u, dtype=float), (x.shape[0], 2))
        v, omega = u[:, 0], u[:, 1]
        bias, gain = self._turn(x)
        followed = gain * omega + bias
        a = followed * h / 2
        theta_mid = x[:, 2] + a
        length = v * h
        s, ds = sinc_and_derivative(a)
        x_next = x.copy()
        x_next[:, 0] += length * s * np.cos(theta_mid)
        x_next[:, 1] += length * s * np.sin(theta_mid)
        x_next[:, 2] += followed * h
        return x_next, (omega, gain, theta_mid, length, s, ds)

    # The ranges ---------------------------------------------------------------------------

    @cached_property
    def _sensor_index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.beacons)}

    def _columns(self, sensors: tuple[str, ...]) -> NDArray[np.int64]:
        try:
            return np.array([self._sensor_index[name] for name in sensors], dtype=int)
        except KeyError as error:
            raise ValueError(f"the model has no range sensor {error.args[0]!r}") from None

    def measure(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray:
        """The ranges of ``sensors`` (names may repeat), m, shape (N, len(sensors))."""
        return self.measure_and_jacobian(x, sensors)[0]

    def measurement_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> NDArray:
        """Rows of ``H`` for ``sensors``, shape (N, len(sensors), n)."""
        return self.measure_and_jacobian(x, sensors)[1]

    def measure_and_jacobian(self, x: NDArray, sensors: tuple[str, ...]) -> tuple[NDArray, NDArray]:
        """:meth:`measure` and :meth:`measurement_jacobian` in one evaluation."""
        x = np.asarray(x, dtype=float)
        columns = self._columns(tuple(sensors))
        places = np.array(list(self.beacons.values()))[columns]  # (k, 2)
        delta = x[:, None, :2] - places[None]  # (N, k, 2)
        distance = np.hypot(delta[..., 0], delta[..., 1])
        calibration = x[:, len(POSE_NAMES) :]
        if self.range_calibration == "scale":
            scale = calibration[:, :1]
        else:
            scale = np.full((x.shape[0], 1), self.range_scale)
        if self.range_calibration == "bias":
            bias = np.broadcast_to(calibration[:, :1], distance.shape)
        elif self.range_calibration == "biases":
            bias = calibration[:, columns]
        else:
            bias = np.broadcast_to(
                np.array(list(self.range_biases.values()))[columns], distance.shape
            )
        outputs = scale * distance + bias
        rows = np.zeros((*distance.shape, x.shape[1]))
        # At the beacon itself the direction is undefined; 0 there keeps H finite.
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = np.where(distance[..., None] > 0, delta / distance[..., None], 0.0)
        rows[..., :2] = scale[..., None] * direction
        first = len(POSE_NAMES)
        if self.range_calibration == "scale":
            rows[..., first] = distance
        elif self.range_calibration == "bias":
            rows[..., first] = 1.0
        elif self.range_calibration == "biases":
            rows[:, np.arange(columns.size), first + columns] = 1.0
        return outputs, rows
