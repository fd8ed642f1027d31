"""The numeric model: dynamics, discrete steps, Jacobians and sensors.

Every function here is generated from :mod:`agv.symbolic` the first time it is needed
(the dynamics and their Jacobians by :mod:`agv.codegen`, once per vehicle; the rest with
``sympy.lambdify(..., cse=True)``), and broadcasts over leading axes: a state array of
shape ``(..., 6)`` and an input array of shape ``(..., 2)`` give results of shape
``(..., 6)``, Jacobians of shape ``(..., 6, 6)`` and so on. :class:`Dynamics` is the same
model on stacks of states, shape ``(N, 6)``, which the filters call.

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
#: Indices of the states that are angles, theta and psi: their differences are wrapped.
ANGLE_STATES = (2, 3)
#: Softening length of the lidar range ``sqrt(x^2 + y^2 + RANGE_SOFTENING^2)``, m.
#: A tenth of the lidar's noise standard deviation: it moves the range by at most 1 mm
#: (at the origin) and by under 0.01 mm once the vehicle is 5 cm away, yet keeps the
#: range differentiable where the vehicle starts.
RANGE_SOFTENING = 1e-3

#: Which equations of motion: derived in :mod:`agv.symbolic`, or the report's printed ones.
Variant = Literal["derived", "report"]
#: How one discrete step is integrated: forward Euler or the classical Runge-Kutta.
Method = Literal["euler", "rk4"]
_VARIANTS = ("derived", "report")
_METHODS = ("euler", "rk4")


def check_variant(variant: str) -> None:
    """Raise ValueError unless ``variant`` names a set of equations of motion."""
    if variant not in _VARIANTS:
        raise ValueError(f"variant must be one of {_VARIANTS}, got {variant!r}")


def check_method(method: str) -> None:
    """Raise ValueError unless ``method`` names a discretisation."""
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")


def _lambdify(args: Sequence, expressions: Sequence) -> Callable:
    import sympy as sp

    return sp.lambdify(args, list(expressions), modules="numpy", cse=True)


@cache
def _state_derivative(variant: str, ipy_slip: bool):
    """``f(x, u)`` of one variant, with the report's EKF-listing slip if asked."""
    from agv import symbolic as sym

    if not ipy_slip:
        return sym.state_derivative(variant)
    equations = sym.equations(variant)
    coriolis = equations.coriolis_vector.copy()
    coriolis[1] = coriolis[1].xreplace({sym.P["Ipz"]: sym.P["Ipy"]})
    return sym.EquationsOfMotion(equations.mass_matrix, coriolis).state_derivative()


@cache
def _expressions(params: VehicleParams, variant: str, ipy_slip: bool, kind: str) -> list:
    """``f`` (kind "f") or ``f``, ``df/dx``, ``df/du`` (kind "jacobians", 54 entries) of
    one vehicle, with its parameters substituted as numbers."""
    from agv import codegen
    from agv import symbolic as sym

    rhs = _state_derivative(variant, ipy_slip)
    values = parameter_substitution(params)
    if kind == "f":
        return codegen.substitute_numbers(list(rhs), values)
    entries = [*rhs, *rhs.jacobian(sym.STATE), *rhs.jacobian(sym.INPUT)]
    return codegen.substitute_numbers(entries, values)


@cache
def _generated(params: VehicleParams, variant: str, ipy_slip: bool, kind: str) -> Callable:
    """A generated function of one vehicle and one set of equations (see agv.codegen).

    ``kind`` is "f" or "jacobians" followed by "-math" or "-numpy" (``f``, or ``f`` with
    ``df/dx`` and ``df/du``, 54 entries), or "step-euler" / "step-rk4": one whole step of
    length ``h`` with its Jacobians, for a single state. Each is made on first use.
    """
    from agv import codegen

    what, _, how = kind.partition("-")
    key = f"dynamics|{_parameter_values(params)!r}|{variant}|{ipy_slip}|{kind}"
    if what == "step":
        name = f"{how}_step"
        return codegen.cached(
            key, "math", name, lambda: _step_program(params, variant, ipy_slip, how)
        )

    def build() -> str:
        from agv import symbolic as sym

        expressions = _expressions(params, variant, ipy_slip, what)
        return codegen.source([*sym.STATE, *sym.INPUT], expressions, how, what)

    return codegen.cached(key, how, what, build)


def _step_program(params: VehicleParams, variant: str, ipy_slip: bool, method: str) -> str:
    """One step with its Jacobians ``(x_next, F, D)``, 54 entries, as one program's source.

    Euler is ``x + h f``, ``I + h df/dx``, ``h df/du``. RK4 is written stage by stage: each
    stage evaluates ``f`` and its Jacobians at its own point (a block of the program), and
    the chain rule ``dk_i/dx = df/dx(s_i) (I + c_i h dk_(i-1)/dx)`` is carried through
    symbols that stand for the stage results, so that the structural zeros of the
    Jacobians drop out of the code. The result is the exact derivative of the RK4 step.
    """
    import sympy as sp

    from agv import codegen
    from agv import symbolic as sym

    jacobians = _expressions(params, variant, ipy_slip, "jacobians")
    state, torque = list(sym.STATE), list(sym.INPUT)
    h = sp.Symbol("h", positive=True)
    identity = sp.eye(6)

    def unpack(entries: list) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        return (
            sp.Matrix(entries[:6]),
            sp.Matrix(6, 6, entries[6:42]),
            sp.Matrix(6, 2, entries[42:]),
        )

    if method == "euler":
        k, fx, fu = unpack(jacobians)
        outputs = [*(sp.Matrix(state) + h * k), *(identity + h * fx), *(h * fu)]
        return codegen.source([*state, *torque, h], outputs, "math", "euler_step")
    steps = []

    def placeholders(prefix: str, values: list) -> list:
        """Symbols for the non-constant values, a block that computes them, and the values
        with the constants kept as numbers."""
        targets, computed, result = [], [], []
        for index, value in enumerate(values):
            if value.free_symbols:
                symbol = sp.Symbol(f"{prefix}_{index}")
                targets.append(symbol)
                computed.append(value)
                result.append(symbol)
            else:
                result.append(value)
        if targets:
            steps.append((targets, computed))
        return result

    def stage(point: list, number: int) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
        renamed = [entry.xreplace(dict(zip(state, point, strict=True))) for entry in jacobians]
        return unpack(placeholders(f"stage{number}", renamed))

    x = sp.Matrix(state)
    k, fx, fu = stage(state, 1)
    dk_dx, dk_du = fx, fu
    total, sum_dx, sum_du = k, dk_dx, dk_du
    for number, (weight, fraction) in enumerate(((2, 0.5), (2, 0.5), (1, 1)), start=2):
        point = placeholders(f"point{number}", list(x + fraction * h * k))
        k, fx, fu = stage(point, number)
        dk_dx = sp.Matrix(
            6, 6, placeholders(f"dx{number}", list(fx * (identity + fraction * h * dk_dx)))
        )
        dk_du = sp.Matrix(6, 2, placeholders(f"du{number}", list(fx * (fraction * h * dk_du) + fu)))
        total, sum_dx, sum_du = total + weight * k, sum_dx + weight * dk_dx, sum_du + weight * dk_du
    outputs = [*(x + h / 6 * total), *(identity + h / 6 * sum_dx), *(h / 6 * sum_du)]
    return codegen.source([*state, *torque, h], outputs, "math", "rk4_step", steps=steps)


def _model_parameter_symbols() -> list:
    from agv import symbolic as sym

    return [sym.P["rp"], sym.P["L"], sym.a, sym.b, sym.P["Ipy"], sym.P["Ipz"]]


@cache
def _compiled_mass_matrix(variant: str) -> Callable:
    from agv import symbolic as sym

    args = [*sym.STATE, *sym.INPUT, *_model_parameter_symbols()]
    return _lambdify(args, sym.equations(variant).mass_matrix)


@cache
def _energy_function() -> Callable:
    from agv import symbolic as sym

    return _lambdify([*sym.STATE, *_model_parameter_symbols()], [sym.physical_kinetic_energy()])


def parameter_substitution(params: VehicleParams | None = None) -> dict:
    """The numbers of the model's parameter symbols (``r_P, L, a, b, I_Py, I_Pz`` and the
    range's softening ``epsilon``) for one vehicle, to substitute into expressions."""
    from agv import symbolic as sym

    values = _parameter_values(_resolve_params(params))
    return {
        **dict(zip(_model_parameter_symbols(), values, strict=True)),
        sym.epsilon: RANGE_SOFTENING,
    }


@cache
def _parameter_values(params: VehicleParams) -> tuple[float, ...]:
    return (params.rp, params.L, params.a, params.b, params.Ipy, params.Ipz)


_DEFAULT_PARAMS = VehicleParams()


def _resolve_params(params: VehicleParams | None) -> VehicleParams:
    if params is None:
        return _DEFAULT_PARAMS
    if not isinstance(params, VehicleParams):
        raise TypeError(f"params must be a VehicleParams, got {type(params).__name__}")
    return params


@dataclass(frozen=True)
class Dynamics:
    """The numeric equations of motion of one vehicle, on stacks of states.

    The methods take states of shape ``(N, 6)`` and torques of shape ``(N, 2)`` (``N``
    states at once: runs of a batch, sigma points) and return arrays with the same leading
    axis; the module's functions wrap them for any leading shape. The code is generated
    from :mod:`agv.symbolic` once per vehicle and variant (:mod:`agv.codegen`): a single
    state is evaluated with ``math`` on floats, a stack with ``numpy`` on its columns.

    Parameters
    ----------
    params : VehicleParams
        The vehicle.
    variant : {"derived", "report"}
        Equations of motion derived from the Lagrangian, or as the report prints them.
    ipy_slip : bool
        Reproduce the report's EKF listing, whose steering equation has ``I_Py`` in its
        Coriolis term where the equations (and the report's UKF listing) have ``I_Pz``.
    """

    params: VehicleParams = _DEFAULT_PARAMS
    variant: Variant = "derived"
    ipy_slip: bool = False

    def __post_init__(self) -> None:
        _resolve_params(self.params)
        check_variant(self.variant)
        if not isinstance(self.ipy_slip, bool):
            raise TypeError(f"ipy_slip must be a bool, got {type(self.ipy_slip).__name__}")

    def _code(self, kind: str) -> Callable:
        return _generated(self.params, self.variant, self.ipy_slip, kind)

    def f(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        """``f(x, u)``, shape (N, 6)."""
        if x.shape[0] == 1:
            return np.array(self._code("f-math")(*x[0].tolist(), *u[0].tolist()))[None, :]
        return self._code("f-numpy")(*x.T, *u.T).T

    def f_and_jacobians(
        self, x: NDArray[np.float64], u: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``f``, ``df/dx`` and ``df/du``, shapes (N, 6), (N, 6, 6), (N, 6, 2)."""
        if x.shape[0] == 1:
            entries = np.array(self._code("jacobians-math")(*x[0].tolist(), *u[0].tolist()))[None]
        else:
            entries = self._code("jacobians-numpy")(*x.T, *u.T).T
        count = x.shape[0]
        return (
            entries[:, :6],
            entries[:, 6:42].reshape(count, 6, 6),
            entries[:, 42:].reshape(count, 6, 2),
        )

    def step(
        self, x: NDArray[np.float64], u: NDArray[np.float64], dt: float, method: Method
    ) -> NDArray[np.float64]:
        """One step of length ``dt`` with the torques ``u`` held, shape (N, 6)."""
        if x.shape[0] == 1:
            return _one_step(lambda state: self.f(state, u), x, dt, method)
        # A stack is stepped in the layout of the generated code: one row per state.
        code, torque = self._code("f-numpy"), u.T
        return _one_step(lambda state: code(*state, *torque), x.T, dt, method).T

    def step_jacobians(
        self, x: NDArray[np.float64], u: NDArray[np.float64], dt: float, method: Method
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The step and its Jacobians ``dx_next/dx``, ``dx_next/du``: (N, 6), (N, 6, 6),
        (N, 6, 2); see :func:`step_jacobians`."""
        if x.shape[0] == 1:
            entries = np.array(self._code(f"step-{method}")(*x[0].tolist(), *u[0].tolist(), dt))
            return entries[None, :6], entries[6:42].reshape(1, 6, 6), entries[42:].reshape(1, 6, 2)
        k, fx, fu = self.f_and_jacobians(x, u)
        if method == "euler":
            return x + dt * k, _IDENTITY + dt * fx, dt * fu
        # Each stage k_i = f(x + c_i dt k_{i-1}, u); carry dk_i/dx and dk_i/du.
        dk_dx, dk_du = fx, fu
        total, sum_dx, sum_du = k, dk_dx, dk_du
        for weight, fraction in ((2, 0.5), (2, 0.5), (1, 1.0)):
            k, fx, fu = self.f_and_jacobians(x + fraction * dt * k, u)
            dk_dx = fx @ (_IDENTITY + fraction * dt * dk_dx)
            dk_du = fx @ (fraction * dt * dk_du) + fu
            total = total + weight * k
            sum_dx = sum_dx + weight * dk_dx
            sum_du = sum_du + weight * dk_du
        return x + dt / 6 * total, _IDENTITY + dt / 6 * sum_dx, dt / 6 * sum_du


_IDENTITY = np.eye(6)


def _one_step(f: Callable, x: NDArray, dt: float, method: Method) -> NDArray:
    """Forward Euler or classical Runge-Kutta for ``x' = f(x)``, in ``x``'s own layout."""
    if method == "euler":
        return x + dt * f(x)
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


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


def _stacked(
    x: ArrayLike, u: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[int, ...]]:
    """States and torques broadcast and flattened to (N, 6), (N, 2), and the lead shape."""
    x = _as_array(x, "x", 6)
    u = _as_array(u, "u", 2)
    lead = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    x = np.broadcast_to(x, (*lead, 6)).reshape(-1, 6)
    u = np.broadcast_to(u, (*lead, 2)).reshape(-1, 2)
    return x, u, lead


def _dynamics(params: VehicleParams | None, variant: str) -> Dynamics:
    check_variant(variant)
    return Dynamics(_resolve_params(params), variant)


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
    dynamics = _dynamics(params, variant)
    x, u, lead = _stacked(x, u)
    return dynamics.f(x, u).reshape(*lead, 6)


def continuous_jacobians(
    x: ArrayLike,
    u: ArrayLike,
    params: VehicleParams | None = None,
    variant: Variant = "derived",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(df/dx, df/du)`` of :func:`continuous_dynamics`, shapes (..., 6, 6) and (..., 6, 2)."""
    dynamics = _dynamics(params, variant)
    x, u, lead = _stacked(x, u)
    _, fx, fu = dynamics.f_and_jacobians(x, u)
    return fx.reshape(*lead, 6, 6), fu.reshape(*lead, 6, 2)


def mass_matrix(
    x: ArrayLike, params: VehicleParams | None = None, variant: Variant = "derived"
) -> NDArray[np.float64]:
    """``M(psi)`` of ``M nu' + C nu = tau`` with ``nu = (phi_dot, psi_dot)``, shape (..., 2, 2)."""
    check_variant(variant)
    x = _as_array(x, "x", 6)
    params = _resolve_params(params)
    args = _arguments(x, np.zeros((*x.shape[:-1], 2)), params)
    return _evaluate(_compiled_mass_matrix(variant), args, (2, 2))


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
    check_method(method)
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
    dynamics = _dynamics(params, variant)
    x, torque, lead = _stacked(x, _as_array(u, "u", 2) + _as_array(w, "w", 2))
    return dynamics.step(x, torque, dt, method).reshape(*lead, 6)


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
    dynamics = _dynamics(params, variant)
    x, torque, lead = _stacked(x, _as_array(u, "u", 2) + _as_array(w, "w", 2))
    _, F, D = dynamics.step_jacobians(x, torque, dt, method)
    return F.reshape(*lead, 6, 6), D.reshape(*lead, 6, 2)


def _check_sensors(sensor_names: Sequence[str]) -> tuple[str, ...]:
    if isinstance(sensor_names, str):
        raise TypeError("sensor_names must be a sequence of names, not a single string")
    names = tuple(sensor_names)
    for name in names:
        if name not in SENSOR_NAMES:
            raise ValueError(f"sensor_names: unknown sensor {name!r}; known: {SENSOR_NAMES}")
    return names


@cache
def _sensor_code(psi_slip: bool, how: str, rows: bool = True) -> Callable:
    """Generated outputs of the four sensors, with their Jacobian rows (4 + 24 entries)
    unless ``rows`` is false."""
    from agv import codegen

    def build() -> str:
        from agv import symbolic as sym

        outputs = sym.measurement_model(RANGE_SOFTENING)
        if psi_slip:
            outputs = {**outputs, "psi": sym.psi_dot}
        values = [outputs[name] for name in SENSOR_NAMES]
        jacobian = [value.diff(state) for value in values for state in sym.STATE] if rows else []
        return codegen.source(list(sym.STATE), [*values, *jacobian], how, "sensors")

    key = f"sensors|{RANGE_SOFTENING!r}|{psi_slip}|{rows}"
    return codegen.cached(key, how, "sensors", build)


@dataclass(frozen=True)
class Sensors:
    """The four sensors' outputs ``h`` and Jacobian rows ``H``, on stacks of states.

    Like :class:`Dynamics`, for states of shape ``(N, 6)``, generated once from
    :func:`agv.symbolic.measurement_model`.

    Parameters
    ----------
    psi_slip : bool
        Reproduce the report's EKF listing, whose measurement function gives the encoder
        the steering *rate* ``psi_dot`` where it measures the steering angle ``psi``.
    """

    psi_slip: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.psi_slip, bool):
            raise TypeError(f"psi_slip must be a bool, got {type(self.psi_slip).__name__}")

    def outputs_and_rows(
        self, x: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """All four outputs, shape (N, 4), and their rows of ``H``, shape (N, 4, 6), in
        the order of :data:`SENSOR_NAMES`."""
        if x.shape[0] == 1:
            entries = np.array(_sensor_code(self.psi_slip, "math")(*x[0].tolist()))[None]
        else:
            entries = _sensor_code(self.psi_slip, "numpy")(*x.T).T
        return entries[:, :4], entries[:, 4:].reshape(-1, 4, 6)

    def outputs(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """All four outputs, shape (N, 4), without the Jacobian."""
        if x.shape[0] == 1:
            return np.array(_sensor_code(self.psi_slip, "math", False)(*x[0].tolist()))[None]
        return _sensor_code(self.psi_slip, "numpy", False)(*x.T).T


def _sensor_columns(x: ArrayLike, sensor_names: Sequence[str]):
    names = _check_sensors(sensor_names)
    x = _as_array(x, "x", 6)
    outputs, rows = Sensors().outputs_and_rows(x.reshape(-1, 6))
    return [SENSOR_NAMES.index(name) for name in names], outputs, rows, x.shape[:-1]


def measure(x: ArrayLike, sensor_names: Sequence[str]) -> NDArray[np.float64]:
    """Noise-free outputs of the named sensors, shape (..., len(sensor_names)).

    ``"phi_dot"`` (gyroscope), ``"psi"`` (encoder), ``"x"`` and ``"d_a"`` (lidar). The
    range ``d_a`` is softened by :data:`RANGE_SOFTENING` so that it is smooth at the origin.
    """
    index, outputs, _, lead = _sensor_columns(x, sensor_names)
    return outputs[:, index].reshape(*lead, len(index))


def measurement_jacobian(x: ArrayLike, sensor_names: Sequence[str]) -> NDArray[np.float64]:
    """``H = dh/dx`` of :func:`measure`, shape (..., len(sensor_names), 6)."""
    index, _, rows, lead = _sensor_columns(x, sensor_names)
    return rows[:, index].reshape(*lead, len(index), 6)
