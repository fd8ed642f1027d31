"""The numeric model: dynamics, discrete steps, Jacobians and sensors.

Every function here is generated from :mod:`agv.symbolic` with
``sympy.lambdify(..., cse=True)`` the first time it is needed, and broadcasts over
leading axes: a state array of shape ``(..., 6)`` and an input array of shape ``(..., 2)``
give results of shape ``(..., 6)``, Jacobians of shape ``(..., 6, 6)`` and so on.

States are in the report's order ``[x, y, theta, psi, psi_dot, phi_dot]``, inputs are
``[tau_phi, tau_psi]``; ``w`` is the noise on the input torques, so the vehicle is driven
by ``u + w``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import positive
from agv.params import VehicleParams

STATE_NAMES = ("x", "y", "theta", "psi", "psi_dot", "phi_dot")
INPUT_NAMES = ("tau_phi", "tau_psi")
SENSOR_NAMES = ("phi_dot", "psi", "x", "d_a")
#: Softening length of the lidar range ``sqrt(x^2 + y^2 + RANGE_SOFTENING^2)``, m.
#: A tenth of the lidar's noise standard deviation: it moves the range by at most 1 mm
#: (at the origin) and by under 0.01 mm once the vehicle is 5 cm away, yet keeps the
#: range differentiable where the vehicle starts.
RANGE_SOFTENING = 1e-3

Variant = Literal["derived", "report"]
Method = Literal["euler", "rk4"]
_VARIANTS = ("derived", "report")
_METHODS = ("euler", "rk4")


@dataclass(frozen=True)
class _Compiled:
    """Lambdified functions of one variant; each returns a flat tuple of entries."""

    dynamics: Callable
    state_jacobian: Callable
    input_jacobian: Callable
    mass_matrix: Callable


def check_variant(variant: str) -> None:
    """Raise ValueError unless ``variant`` names a set of equations of motion."""
    if variant not in _VARIANTS:
        raise ValueError(f"variant must be one of {_VARIANTS}, got {variant!r}")


def _lambdify(args: Sequence, expressions: Sequence) -> Callable:
    import sympy as sp

    return sp.lambdify(args, list(expressions), modules="numpy", cse=True)


@cache
def _compiled(variant: str) -> _Compiled:
    from agv import symbolic as sym

    rhs = sym.state_derivative(variant)
    parameters = [sym.P["rp"], sym.P["L"], sym.a, sym.b, sym.P["Ipy"], sym.P["Ipz"]]
    args = [*sym.STATE, *sym.INPUT, *parameters]
    mass = sym.equations(variant).mass_matrix
    return _Compiled(
        dynamics=_lambdify(args, rhs),
        state_jacobian=_lambdify(args, rhs.jacobian(sym.STATE)),
        input_jacobian=_lambdify(args, rhs.jacobian(sym.INPUT)),
        mass_matrix=_lambdify(args, mass),
    )


@cache
def _energy_function() -> Callable:
    from agv import symbolic as sym

    parameters = [sym.P["rp"], sym.P["L"], sym.a, sym.b, sym.P["Ipy"], sym.P["Ipz"]]
    return _lambdify([*sym.STATE, *parameters], [sym.physical_kinetic_energy()])


@cache
def _sensor_functions(name: str) -> tuple[Callable, Callable]:
    from agv import symbolic as sym

    expression = sym.measurement_model(RANGE_SOFTENING)[name]
    row = [expression.diff(state) for state in sym.STATE]
    return _lambdify(list(sym.STATE), [expression]), _lambdify(list(sym.STATE), row)


@cache
def _parameter_values(params: VehicleParams) -> tuple[float, ...]:
    return (params.rp, params.L, params.a, params.b, params.Ipy, params.Ipz)


def _resolve_params(params: VehicleParams | None) -> VehicleParams:
    if params is None:
        return VehicleParams()
    if not isinstance(params, VehicleParams):
        raise TypeError(f"params must be a VehicleParams, got {type(params).__name__}")
    return params


def _as_array(value: ArrayLike, name: str, size: int) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.ndim == 0 or array.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}), got {array.shape}")
    return array


def _evaluate(function: Callable, args: Sequence, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Call a lambdified function and stack its entries into ``(..., *shape)``."""
    entries = np.broadcast_arrays(*(np.asarray(e, dtype=float) for e in function(*args)), *args)
    lead = entries[0].shape
    stacked = np.stack(entries[: int(np.prod(shape))], axis=-1)
    return stacked.reshape(*lead, *shape)


def _arguments(x: NDArray, u: NDArray | None, params: VehicleParams) -> list:
    columns = [x[..., i] for i in range(6)]
    if u is not None:
        columns += [u[..., 0], u[..., 1]]
    return columns + list(_parameter_values(params))


def continuous_dynamics(
    x: ArrayLike,
    u: ArrayLike,
    params: VehicleParams | None = None,
    variant: Variant = "derived",
) -> NDArray[np.float64]:
    """The state derivative ``f(x, u)``.

    Parameters
    ----------
    x : array_like, shape (..., 6)
        States ``[x, y, theta, psi, psi_dot, phi_dot]``.
    u : array_like, shape (..., 2)
        Torques ``[tau_phi, tau_psi]``, Nm; broadcast against ``x``.
    params : VehicleParams, optional
        The vehicle; the report's forklift by default.
    variant : {"derived", "report"}
        Which equations of motion: derived from the Lagrangian, or as printed in the report.

    Returns
    -------
    numpy.ndarray, shape (..., 6)
    """
    check_variant(variant)
    x = _as_array(x, "x", 6)
    u = _as_array(u, "u", 2)
    params = _resolve_params(params)
    return _evaluate(_compiled(variant).dynamics, _arguments(x, u, params), (6,))


def continuous_jacobians(
    x: ArrayLike,
    u: ArrayLike,
    params: VehicleParams | None = None,
    variant: Variant = "derived",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(df/dx, df/du)`` of :func:`continuous_dynamics`, shapes (..., 6, 6) and (..., 6, 2)."""
    check_variant(variant)
    x = _as_array(x, "x", 6)
    u = _as_array(u, "u", 2)
    params = _resolve_params(params)
    compiled = _compiled(variant)
    args = _arguments(x, u, params)
    return _evaluate(compiled.state_jacobian, args, (6, 6)), _evaluate(
        compiled.input_jacobian, args, (6, 2)
    )


def mass_matrix(
    x: ArrayLike, params: VehicleParams | None = None, variant: Variant = "derived"
) -> NDArray[np.float64]:
    """``M(psi)`` of ``M nu' + C nu = tau`` with ``nu = (phi_dot, psi_dot)``, shape (..., 2, 2)."""
    check_variant(variant)
    x = _as_array(x, "x", 6)
    params = _resolve_params(params)
    args = _arguments(x, np.zeros((*x.shape[:-1], 2)), params)
    return _evaluate(_compiled(variant).mass_matrix, args, (2, 2))


def kinetic_energy(x: ArrayLike, params: VehicleParams | None = None) -> NDArray[np.float64]:
    """The kinetic energy of chassis and wheels, J, shape (...).

    This is the physical energy, the same for both variants: the report's equations are
    judged by whether they keep its balance with the work of the torques.
    """
    x = _as_array(x, "x", 6)
    params = _resolve_params(params)
    return _evaluate(_energy_function(), _arguments(x, None, params), (1,))[..., 0]


def input_power(x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
    """Power of the two torques, ``tau_phi phi_dot + tau_psi psi_dot``, W, shape (...)."""
    x = _as_array(x, "x", 6)
    u = _as_array(u, "u", 2)
    return u[..., 0] * x[..., 5] + u[..., 1] * x[..., 4]


def _check_step(dt: float, method: str) -> None:
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    positive(dt, "dt")


def discrete_step(
    x: ArrayLike,
    u: ArrayLike,
    w: ArrayLike,
    dt: float,
    params: VehicleParams | None = None,
    method: Method = "euler",
    variant: Variant = "derived",
) -> NDArray[np.float64]:
    """One step of length ``dt`` with the torques ``u + w`` held constant.

    Parameters
    ----------
    x : array_like, shape (..., 6)
        State at the start of the step.
    u, w : array_like, shape (..., 2)
        Nominal torques and their noise, Nm.
    dt : float
        Step length, s.
    params : VehicleParams, optional
        The vehicle.
    method : {"euler", "rk4"}
        Forward Euler ``x + dt f`` (the report's choice) or classical Runge-Kutta.
    variant : {"derived", "report"}
        Which equations of motion.

    Returns
    -------
    numpy.ndarray, shape (..., 6)
    """
    _check_step(dt, method)
    torque = _as_array(u, "u", 2) + _as_array(w, "w", 2)

    def f(state: NDArray) -> NDArray:
        return continuous_dynamics(state, torque, params, variant)

    x = _as_array(x, "x", 6)
    if method == "euler":
        return x + dt * f(x)
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def step_jacobians(
    x: ArrayLike,
    u: ArrayLike,
    w: ArrayLike,
    dt: float,
    params: VehicleParams | None = None,
    method: Method = "euler",
    variant: Variant = "derived",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Jacobians of :func:`discrete_step`: ``F = dx_next/dx`` and ``D = dx_next/dw``.

    Both are built from the symbolic Jacobians ``df/dx`` and ``df/du``: for Euler
    ``F = I + dt df/dx`` and ``D = dt df/du``; for RK4 the chain rule through the four
    stages, which is exact (no finite differences) and avoids differentiating the nested
    RK4 expression symbolically.

    Returns
    -------
    F : numpy.ndarray, shape (..., 6, 6)
    D : numpy.ndarray, shape (..., 6, 2)
    """
    _check_step(dt, method)
    x = _as_array(x, "x", 6)
    torque = _as_array(u, "u", 2) + _as_array(w, "w", 2)
    identity = np.eye(6)

    def stage(state: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        value = continuous_dynamics(state, torque, params, variant)
        return (value, *continuous_jacobians(state, torque, params, variant))

    if method == "euler":
        _, fx, fu = stage(x)
        return identity + dt * fx, dt * fu
    # Each stage k_i = f(x + c_i dt k_{i-1}, u + w); carry dk_i/dx and dk_i/dw.
    k, fx, fu = stage(x)
    dk_dx, dk_dw = fx, fu
    sum_dx, sum_dw = dk_dx.copy(), dk_dw.copy()
    for weight, fraction in ((2, 0.5), (2, 0.5), (1, 1.0)):
        k, fx, fu = stage(x + fraction * dt * k)
        dk_dx = fx @ (identity + fraction * dt * dk_dx)
        dk_dw = fx @ (fraction * dt * dk_dw) + fu
        sum_dx += weight * dk_dx
        sum_dw += weight * dk_dw
    return identity + dt / 6 * sum_dx, dt / 6 * sum_dw


def _check_sensors(sensor_names: Sequence[str]) -> tuple[str, ...]:
    if isinstance(sensor_names, str):
        raise TypeError("sensor_names must be a sequence of names, not a single string")
    names = tuple(sensor_names)
    for name in names:
        if name not in SENSOR_NAMES:
            raise ValueError(f"sensor_names: unknown sensor {name!r}; known: {SENSOR_NAMES}")
    return names


def measure(x: ArrayLike, sensor_names: Sequence[str]) -> NDArray[np.float64]:
    """Noise-free outputs of the named sensors, shape (..., len(sensor_names)).

    ``"phi_dot"`` (gyroscope), ``"psi"`` (encoder), ``"x"`` and ``"d_a"`` (lidar). The
    range ``d_a`` is softened by :data:`RANGE_SOFTENING` so that it is smooth at the origin.
    """
    names = _check_sensors(sensor_names)
    x = _as_array(x, "x", 6)
    columns = [x[..., i] for i in range(6)]
    outputs = [_evaluate(_sensor_functions(n)[0], columns, (1,))[..., 0] for n in names]
    return np.stack(outputs, axis=-1) if outputs else np.zeros((*x.shape[:-1], 0))


def measurement_jacobian(x: ArrayLike, sensor_names: Sequence[str]) -> NDArray[np.float64]:
    """``H = dh/dx`` of :func:`measure`, shape (..., len(sensor_names), 6)."""
    names = _check_sensors(sensor_names)
    x = _as_array(x, "x", 6)
    columns = [x[..., i] for i in range(6)]
    rows = [_evaluate(_sensor_functions(n)[1], columns, (6,)) for n in names]
    return np.stack(rows, axis=-2) if rows else np.zeros((*x.shape[:-1], 0, 6))
