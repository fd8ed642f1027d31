"""Nonlinear observability: which states the sensors determine, where, and how well.

A state is locally observable from the sensors if the outputs and their time derivatives
along the motion, the Lie derivatives ``L_f^k h``, determine it: the rank test asks
whether the Jacobian of

    [h(x), L_f h(x), L_f^2 h(x), ...],   L_f^(k+1) h = d(L_f^k h)/dx f(x, u),

with respect to the state has full rank 6 (Hermann and Krener 1977). Everything here is
derived in sympy from :mod:`agv.symbolic` (the equations of motion and the sensors), with
the torques held at given values (the derivatives of the inputs are zero on each piece
of the piecewise-constant profile).

The rank says yes or no; how *well* a state is determined is a matter of scale. For the
smallest singular value and the condition number along a trajectory the matrix is made
dimensionless: each row ``L_f^k h_i`` is divided by the sensor's noise standard deviation
and multiplied by ``T^k`` (a time scale: an output's ``k``-th derivative times ``T^k`` is
its change over ``T``), and each column multiplied by the prior standard deviation of its
state. A singular value of 1 then means: over ``T`` the sensors see a change of one noise
standard deviation when the state moves by one prior standard deviation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike, NDArray

from agv import symbolic as sym
from agv.model import SENSOR_NAMES, parameter_substitution
from agv.params import VehicleParams


def _check_sensors(sensors: Sequence[str]) -> tuple[str, ...]:
    if isinstance(sensors, str):
        raise TypeError("sensors must be a sequence of names, not a single string")
    names = tuple(sensors)
    unknown = sorted(set(names) - set(SENSOR_NAMES))
    if unknown or not names:
        raise ValueError(f"sensors must be a non-empty selection of {SENSOR_NAMES}, got {names}")
    return names


@cache
def lie_derivatives(order: int, sensors: tuple[str, ...] = SENSOR_NAMES) -> sp.Matrix:
    """``[L_f^k h_i]`` for ``k = 0..order`` and each sensor, stacked by order then sensor.

    In the state and input symbols of :mod:`agv.symbolic`, with the parameters ``a``,
    ``b``, ``r_P``, ``L``, ``I_Py``, ``I_Pz`` and the range's softening as symbols. A
    selection of the sensors takes its rows from the derivation for all of them (derived
    once, cached), so leaving sensors out in turn costs no new derivation.
    """
    if isinstance(order, bool) or not isinstance(order, int) or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order!r}")
    sensors = _check_sensors(sensors)
    if sensors != SENSOR_NAMES:
        return lie_derivatives(order)[_rows(order, sensors), :]
    f = sym.state_derivative("derived")
    outputs = sym.measurement_model()
    rows = [outputs[name] for name in sensors]
    stacked = list(rows)
    for _ in range(order):
        rows = [(sp.Matrix([row]).jacobian(sym.STATE) * f)[0] for row in rows]
        stacked += rows
    return sp.Matrix(stacked)


def _rows(order: int, sensors: tuple[str, ...]) -> list[int]:
    """The rows of ``sensors`` in the matrices for all sensors, by order then sensor."""
    m = len(SENSOR_NAMES)
    return [k * m + SENSOR_NAMES.index(name) for k in range(order + 1) for name in sensors]


@cache
def observability_matrix(order: int, sensors: tuple[str, ...] = SENSOR_NAMES) -> sp.Matrix:
    """The Jacobian of :func:`lie_derivatives` in the state, ``(order + 1) m x 6``."""
    sensors = _check_sensors(sensors)
    if sensors != SENSOR_NAMES:
        return observability_matrix(order)[_rows(order, sensors), :]
    return lie_derivatives(order, sensors).jacobian(sym.STATE)


def symbolic_rank(
    point: dict, order: int, sensors: Sequence[str] = SENSOR_NAMES
) -> tuple[int, sp.Matrix]:
    """The exact rank of the observability matrix at a point given by symbol values.

    Parameters
    ----------
    point : dict
        Values (numbers or expressions) for some of the state and input symbols, e.g.
        ``{x: 0, y: 0, theta: 0, psi: 0, psi_dot: 0, phi_dot: 0}`` for rest at the
        origin; the symbols left free are kept symbolic (generic values).
    order, sensors
        As for :func:`observability_matrix`.

    Returns
    -------
    rank : int
    matrix : sympy.Matrix
        The matrix at the point, simplified.
    """
    matrix = observability_matrix(order, _check_sensors(sensors)).subs(point)
    matrix = matrix.applyfunc(sp.simplify)
    return matrix.rank(simplify=True), matrix


@cache
def _numeric(order: int, params: VehicleParams):
    """Generated code of the matrix for all sensors (a selection takes its rows)."""
    from agv import codegen

    values = parameter_substitution(params)
    entries = codegen.substitute_numbers(list(observability_matrix(order)), values)
    return codegen.generate([*sym.STATE, *sym.INPUT], entries, "numpy", "observability")


def numeric_matrix(
    states: ArrayLike,
    inputs: ArrayLike,
    order: int,
    sensors: Sequence[str] = SENSOR_NAMES,
    params: VehicleParams | None = None,
) -> NDArray[np.float64]:
    """The observability matrix at each of ``states`` with the torques ``inputs``.

    Parameters
    ----------
    states : array_like, shape (N, 6)
    inputs : array_like, shape (N, 2) or (2,)
    order, sensors
        As for :func:`observability_matrix`.
    params : VehicleParams, optional

    Returns
    -------
    numpy.ndarray, shape (N, (order + 1) m, 6)
    """
    sensors = _check_sensors(sensors)
    states = np.atleast_2d(np.asarray(states, dtype=float))
    inputs = np.broadcast_to(np.asarray(inputs, dtype=float), (states.shape[0], 2))
    function = _numeric(order, params or VehicleParams())
    out = function(*states.T, *inputs.T)
    full = out.T.reshape(states.shape[0], (order + 1) * len(SENSOR_NAMES), 6)
    return full[:, _rows(order, sensors)]


@dataclass(frozen=True, eq=False)
class LocalObservability:
    """The scaled observability matrix's singular values along a trajectory.

    Attributes
    ----------
    singular_values : numpy.ndarray, shape (N, 6)
        Largest first.
    rank : numpy.ndarray of int, shape (N,)
        Numerical rank: singular values above ``tolerance`` times the largest.
    weakest : numpy.ndarray, shape (N, 6)
        The right singular vector of the smallest singular value: the combination of
        (scaled) states the sensors see least, sign-normalised.
    """

    singular_values: NDArray[np.float64]
    rank: NDArray[np.int64]
    weakest: NDArray[np.float64]

    @property
    def smallest(self) -> NDArray[np.float64]:
        """The smallest singular value at each point."""
        return self.singular_values[:, -1]

    @property
    def condition(self) -> NDArray[np.float64]:
        """Largest over smallest singular value (infinite where the rank is deficient)."""
        with np.errstate(divide="ignore"):
            return self.singular_values[:, 0] / self.singular_values[:, -1]


def local_observability(
    states: ArrayLike,
    inputs: ArrayLike,
    *,
    order: int,
    sensors: Sequence[str],
    noise_std: Sequence[float],
    state_std: ArrayLike,
    time_scale: float,
    params: VehicleParams | None = None,
    tolerance: float = 1e-9,
) -> LocalObservability:
    """Scaled singular values of the observability matrix at each of ``states``.

    Parameters
    ----------
    states, inputs, order, sensors, params
        As for :func:`numeric_matrix`.
    noise_std : sequence of float
        Each sensor's noise standard deviation (its row's unit).
    state_std : array_like, shape (6,)
        Each state's scale (its column's unit), e.g. the prior standard deviations.
    time_scale : float
        ``T``, s: the row of ``L_f^k h`` is multiplied by ``T^k``.
    tolerance : float
        Relative threshold of the numerical rank.

    Returns
    -------
    LocalObservability
    """
    sensors = _check_sensors(sensors)
    matrix = numeric_matrix(states, inputs, order, sensors, params)
    noise_std = np.asarray(noise_std, dtype=float)
    if noise_std.shape != (len(sensors),) or np.any(noise_std <= 0):
        raise ValueError(f"noise_std must hold {len(sensors)} positive values")
    rows = np.concatenate([time_scale**k / noise_std for k in range(order + 1)])
    scaled = matrix * rows[:, None] * np.asarray(state_std, dtype=float)
    _, values, vectors = np.linalg.svd(scaled)
    weakest = vectors[:, -1, :]
    largest = np.argmax(np.abs(weakest), axis=1)
    weakest = weakest * np.sign(weakest[np.arange(weakest.shape[0]), largest])[:, None]
    rank = np.sum(values > tolerance * values[:, :1], axis=1)
    return LocalObservability(values, rank, weakest)


#: The sensor left out, and the motion of the plane the other three do not see.
UNSEEN_MOTIONS = {
    "x": "rotation about the reflector",
    "d_a": "translation along y",
}


def _check_left_out(left_out: str) -> None:
    if left_out not in UNSEEN_MOTIONS:
        raise ValueError(f"left_out must be one of {tuple(UNSEEN_MOTIONS)}, got {left_out!r}")


def unseen_motion(states: ArrayLike, left_out: str, amount: float) -> NDArray[np.float64]:
    """The states moved by the symmetry that the sensors other than ``left_out`` do not see.

    Nothing in the equations of motion depends on where the vehicle is or where it heads:
    a rotation of the plane (positions turned, heading ``theta`` plus the angle) or a
    translation maps every trajectory onto a trajectory under the same torques. The
    gyroscope and the steering encoder read the vehicle's own rates and angle and see
    neither; the lidar's abscissa ``x`` does not change under a translation along ``y``,
    its range ``sqrt(x^2 + y^2 + rho_0^2)`` under a rotation about the reflector at the
    origin. Without ``x`` the rotation by ``amount`` rad about the origin is unseen, without
    the range (``"d_a"``) the translation by ``amount`` m along ``y``.

    Parameters
    ----------
    states : array_like, shape (..., 6)
    left_out : {"x", "d_a"}
    amount : float
        The angle (rad) or the distance (m).

    Returns
    -------
    numpy.ndarray, shape (..., 6)
    """
    _check_left_out(left_out)
    moved = np.array(states, dtype=float)
    if left_out == "d_a":
        moved[..., 1] += amount
        return moved
    c, s = np.cos(amount), np.sin(amount)
    x, y = moved[..., 0].copy(), moved[..., 1].copy()
    moved[..., 0], moved[..., 1] = c * x - s * y, s * x + c * y
    moved[..., 2] += amount
    return moved


def unseen_direction(states: ArrayLike, left_out: str) -> NDArray[np.float64]:
    """The unit direction of :func:`unseen_motion` at ``states``, shape (..., 6).

    Its derivative in ``amount`` at 0: ``(-y, x, 1, 0, 0, 0)`` for the rotation,
    ``(0, 1, 0, 0, 0, 0)`` for the translation, divided by its length. The observability
    matrix of the other sensors maps it to zero at every state and every order.
    """
    _check_left_out(left_out)
    states = np.asarray(states, dtype=float)
    direction = np.zeros(states.shape)
    if left_out == "d_a":
        direction[..., 1] = 1.0
        return direction
    direction[..., 0], direction[..., 1], direction[..., 2] = -states[..., 1], states[..., 0], 1.0
    return direction / np.linalg.norm(direction, axis=-1, keepdims=True)


@dataclass(frozen=True)
class SymmetryCheck:
    """A trajectory and the one from its moved start, stepped side by side.

    Attributes
    ----------
    state_gap : float
        The largest difference between the moved trajectory and the trajectory of the
        moved start (0 up to round-off if the motion commutes with the flow).
    output_gap : float
        The largest change of the outputs of the sensors other than ``left_out``.
    left_out_change : float
        The largest change of the left-out sensor's output (far from 0: it sees the motion).
    """

    state_gap: float
    output_gap: float
    left_out_change: float


def check_symmetry(
    x0: ArrayLike,
    torques: ArrayLike,
    dt: float,
    left_out: str,
    amount: float,
    params: VehicleParams | None = None,
) -> SymmetryCheck:
    """Step ``x0`` and its :func:`unseen_motion` under the same torques and compare.

    Parameters
    ----------
    x0 : array_like, shape (6,)
    torques : array_like, shape (N, 2)
        The applied torques of each step, held over it (e.g. a run's ``u_applied``).
    dt : float
        Step length, s; each step is one classical Runge-Kutta step.
    left_out, amount
        As for :func:`unseen_motion`.
    params : VehicleParams, optional

    Returns
    -------
    SymmetryCheck
    """
    from agv import model

    _check_left_out(left_out)
    state = np.stack([np.asarray(x0, dtype=float), unseen_motion(x0, left_out, amount)])
    trajectory = [state]
    for torque in np.asarray(torques, dtype=float):
        state = model.discrete_step(state, torque, np.zeros(2), dt, params, "rk4")
        trajectory.append(state)
    original, moved = np.swapaxes(np.array(trajectory), 0, 1)
    kept = tuple(name for name in SENSOR_NAMES if name != left_out)
    return SymmetryCheck(
        state_gap=float(np.abs(unseen_motion(original, left_out, amount) - moved).max()),
        output_gap=float(np.abs(model.measure(moved, kept) - model.measure(original, kept)).max()),
        left_out_change=float(
            np.abs(model.measure(moved, (left_out,)) - model.measure(original, (left_out,))).max()
        ),
    )
