"""The equations of motion of the AGV, derived in sympy from first principles.

The derivation follows the steps of the book's first chapter:

1. generalised coordinates ``q = (x, y, theta, psi, phi, phi_A1, phi_A2)``: the pose of the
   front axle midpoint, the steering angle, the spin of the rear wheel and of the two
   front wheels;
2. five nonholonomic constraints ``A(q) q' = 0``: the front axle does not slip sideways, the
   rear wheel rolls without slipping and without sideways slip, the front wheels roll;
3. their null space ``q' = S(q) nu`` with the independent speeds ``nu = (phi', psi')``;
4. the kinetic energy of the chassis and of the three wheels (translation, spin, yaw);
5. Lagrange-d'Alembert: the Euler-Lagrange expressions projected onto the null space,
   ``S^T (d/dt dT/dq' - dT/dq - Q) = 0``, which gives ``M(psi) nu' + C(psi, nu) nu = tau``;
6. the report's constants ``a``, ``b`` and ``c`` read off the kinetic energy written in the
   body velocities, and the equations rewritten in them.

The report's printed equations (:func:`report_equations`) are kept beside the derived ones
so that the two can be compared term by term. Everything is computed once per process and
cached.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

#: Names of the primitive parameters, as in :class:`agv.params.VehicleParams`.
PRIMITIVE_NAMES = ("Mv", "ma", "mp", "L", "d", "l", "ra", "rp", "Iaz", "Ipz", "Iay", "Ipy", "Igz")
_PRIMITIVE_LATEX = (
    "M_V", "m_A", "m_P", "L", "d", "l", "r_A", "r_P", "I_Az", "I_Pz", "I_Ay", "I_Py", "I_Gz",
)  # fmt: skip

#: Parameters of the primitive model, by :class:`agv.params.VehicleParams` name.
P = {
    name: sp.Symbol(latex, positive=True)
    for name, latex in zip(PRIMITIVE_NAMES, _PRIMITIVE_LATEX, strict=True)
}
#: The report's lumped constants.
a, b, c = sp.symbols("a b c", positive=True)
#: Time, the one that sympy's dynamic symbols depend on.
t = dynamicsymbols._t
#: The names of the parameters the equations of motion depend on once written in a, b.
MODEL_PARAMETER_NAMES = ("rp", "L", "a", "b", "Ipy", "Ipz")

#: State symbols in the report's order, inputs and input noise.
x, y, theta, psi = sp.symbols("x y theta psi", real=True)
psi_dot, phi_dot = sp.symbols(r"\dot{\psi} \dot{\varphi}", real=True)
psi_ddot, phi_ddot = sp.symbols(r"\ddot{\psi} \ddot{\varphi}", real=True)
tau_phi, tau_psi = sp.symbols(r"\tau_\varphi \tau_\psi", real=True)
STATE = sp.Matrix([x, y, theta, psi, psi_dot, phi_dot])
INPUT = sp.Matrix([tau_phi, tau_psi])


@dataclass(frozen=True)
class Derivation:
    """Every intermediate result of the derivation, for the book to show.

    Attributes
    ----------
    q : sympy.Matrix
        Generalised coordinates (functions of ``t``).
    A : sympy.Matrix
        Constraint matrix, ``A(q) q' = 0``, one row per constraint.
    constraint_names : tuple of str
        What each row of ``A`` says.
    S : sympy.Matrix
        Null-space basis: ``q' = S(q) nu`` with ``nu = (phi', psi')``.
    nu : sympy.Matrix
        The independent speeds ``(phi', psi')`` as functions of ``t``.
    kinetic_energy : sympy.Expr
        Kinetic energy of the chassis and the three wheels in ``q`` and ``q'``.
    body_energy : sympy.Expr
        The same energy in the body velocities ``(v, w, theta', psi', phi')`` of the front
        axle midpoint (``v`` along the chassis, ``w`` sideways), before the front axle's
        no-slip constraint ``w = 0`` is imposed.
    body_velocities : tuple of sympy.Symbol
        ``(v, w, theta', psi', phi')``.
    lumped : dict
        ``{a: ..., b: ..., c: ...}`` read off ``body_energy``: ``a = d2T/dv2``,
        ``b = (1/2) d2T/dtheta'2`` (so that ``T`` holds ``b theta'^2``), ``c = -d2T/dw dtheta'``.
    generalized_forces : sympy.Matrix
        ``Q``, the torques' virtual work per coordinate.
    projected : sympy.Matrix
        ``S^T (d/dt dT/dq' - dT/dq - Q)`` with the constraints imposed, in the state
        symbols: the two equations of motion, each equal to zero.
    mass_matrix_primitive : sympy.Matrix
        ``M(psi)`` in the primitive parameters.
    mass_matrix, coriolis_vector : sympy.Matrix
        ``M(psi)`` and ``C(psi, nu) nu`` in ``a``, ``b``, ``Ipy``, ``Ipz``, ``rp``, ``L``.
    """

    q: sp.Matrix
    A: sp.Matrix
    constraint_names: tuple[str, ...]
    S: sp.Matrix
    nu: sp.Matrix
    kinetic_energy: sp.Expr
    body_energy: sp.Expr
    body_velocities: tuple[sp.Symbol, ...]
    lumped: dict
    generalized_forces: sp.Matrix
    projected: sp.Matrix
    mass_matrix_primitive: sp.Matrix
    mass_matrix: sp.Matrix
    coriolis_vector: sp.Matrix


@dataclass(frozen=True)
class EquationsOfMotion:
    """``M(psi) nu' + C(psi, nu) nu = tau`` for ``nu = (phi', psi')``, in a and b."""

    mass_matrix: sp.Matrix
    coriolis_vector: sp.Matrix

    def torques(self) -> sp.Matrix:
        """The right-hand side ``tau`` as a function of the accelerations."""
        return self.mass_matrix * sp.Matrix([phi_ddot, psi_ddot]) + self.coriolis_vector

    def accelerations(self) -> sp.Matrix:
        """``nu' = M^-1 (tau - C nu)``, simplified."""
        (m11, m12), (m21, m22) = self.mass_matrix.tolist()
        determinant = sp.expand(m11 * m22 - m12 * m21)
        adjugate = sp.Matrix([[m22, -m12], [-m21, m11]])
        rhs = INPUT - self.coriolis_vector
        return (adjugate * rhs).applyfunc(lambda entry: _tidy(entry / determinant, (psi,)))

    def state_derivative(self) -> sp.Matrix:
        """The six-state right-hand side ``f(x, u)`` in the report's state order."""
        rp, L = P["rp"], P["L"]
        nu_dot = self.accelerations()
        return sp.Matrix(
            [
                rp * phi_dot * sp.cos(theta) * sp.cos(psi),
                rp * phi_dot * sp.sin(theta) * sp.cos(psi),
                -rp * phi_dot * sp.sin(psi) / L,
                psi_dot,
                nu_dot[1],
                nu_dot[0],
            ]
        )

    def kinetic_energy(self) -> sp.Expr:
        """``(1/2) nu^T M nu``, the energy whose balance these equations keep."""
        nu = sp.Matrix([phi_dot, psi_dot])
        return sp.expand((nu.T * self.mass_matrix * nu)[0] / 2)


def _planar(angle: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """Unit vectors along and to the left of a heading ``angle``."""
    return (
        sp.Matrix([sp.cos(angle), sp.sin(angle)]),
        sp.Matrix([-sp.sin(angle), sp.cos(angle)]),
    )


def _half_square(vector: sp.Matrix) -> sp.Expr:
    return (vector.T * vector)[0] / 2


def _tidy(expr: sp.Expr, angles: tuple[sp.Expr, ...]) -> sp.Expr:
    """Simplify a rational expression in sines and cosines of ``angles``.

    Sines and cosines of sums are expanded, then numerator and denominator are reduced
    modulo ``sin^2 + cos^2 = 1`` (a polynomial remainder, exact and much faster than
    :func:`sympy.simplify` on these expressions) and the fraction is cancelled.
    """
    pairs = [(sp.Dummy("s"), sp.Dummy("c"), angle) for angle in angles]
    to_poly = {}
    for sin_symbol, cos_symbol, angle in pairs:
        to_poly[sp.sin(angle)] = sin_symbol
        to_poly[sp.cos(angle)] = cos_symbol
    polynomial = sp.expand_trig(expr).subs(to_poly)
    numerator, denominator = sp.fraction(sp.together(polynomial))
    parts = []
    for part in (numerator, denominator):
        part = sp.expand(part)
        for sin_symbol, cos_symbol, _ in pairs:
            part = sp.rem(part, sin_symbol**2 + cos_symbol**2 - 1, sin_symbol)
        parts.append(part)
    reduced = sp.cancel(parts[0] / parts[1])
    back = {}
    for sin_symbol, cos_symbol, angle in pairs:
        back[sin_symbol] = sp.sin(angle)
        back[cos_symbol] = sp.cos(angle)
    return reduced.subs(back)


def _tidy_matrix(matrix: sp.Matrix, angles: tuple[sp.Expr, ...]) -> sp.Matrix:
    return matrix.applyfunc(lambda entry: _tidy(entry, angles))


@cache
def derive() -> Derivation:
    """Derive the equations of motion from the Lagrangian with nonholonomic constraints.

    Returns
    -------
    Derivation
        Every intermediate result; cached, so later calls cost nothing.
    """
    Mv, ma, mp, L, d, l, ra, rp = (  # noqa: E741 - the report's names
        P[k] for k in ("Mv", "ma", "mp", "L", "d", "l", "ra", "rp")
    )
    Iaz, Ipz, Iay, Ipy, Igz = (P[k] for k in ("Iaz", "Ipz", "Iay", "Ipy", "Igz"))

    # 1. Generalised coordinates.
    qx, qy, qth, qpsi, qphi, qa1, qa2 = dynamicsymbols("x y theta psi varphi varphi_A1 varphi_A2")
    q = sp.Matrix([qx, qy, qth, qpsi, qphi, qa1, qa2])
    qd = q.diff(t)

    # Points: front axle midpoint O, centre of mass G, rear wheel P, front wheels F1 (left), F2.
    along, left = _planar(qth)
    wheel_along, wheel_left = _planar(qth + qpsi)
    origin = sp.Matrix([qx, qy])
    positions = {
        "G": origin - l * along,
        "P": origin - L * along,
        "F1": origin + d * left,
        "F2": origin - d * left,
    }
    velocity = {name: pos.diff(t) for name, pos in positions.items()}
    v_origin = origin.diff(t)

    # 2. Constraints, each linear in q'.
    constraint_names = (
        "front axle: no sideways slip",
        "rear wheel: rolls without slipping",
        "rear wheel: no sideways slip",
        "left front wheel: rolls",
        "right front wheel: rolls",
    )
    constraints = [
        (v_origin.T * left)[0],
        (velocity["P"].T * wheel_along)[0] - rp * qd[4],
        (velocity["P"].T * wheel_left)[0],
        (velocity["F1"].T * along)[0] - ra * qd[5],
        (velocity["F2"].T * along)[0] - ra * qd[6],
    ]
    time_angles = (qth, qpsi)
    A = _tidy_matrix(sp.Matrix(constraints).jacobian(qd), time_angles)

    # 3. Null space: solve for the dependent speeds in terms of nu = (phi', psi').
    nu = sp.Matrix([qd[4], qd[3]])
    dependent = [qd[0], qd[1], qd[2], qd[5], qd[6]]
    solution = sp.solve(list(A * qd), dependent, dict=True)[0]
    qd_in_nu = sp.Matrix([_tidy(solution.get(s, s), time_angles) for s in qd])
    S = qd_in_nu.jacobian(nu)

    # 4. Kinetic energy.
    chassis = Mv * _half_square(velocity["G"]) + Igz * qd[2] ** 2 / 2
    rear = mp * _half_square(velocity["P"]) + Ipz * (qd[2] + qd[3]) ** 2 / 2 + Ipy * qd[4] ** 2 / 2
    front = (
        ma * (_half_square(velocity["F1"]) + _half_square(velocity["F2"]))
        + 2 * Iaz * qd[2] ** 2 / 2
        + Iay * (qd[5] ** 2 + qd[6] ** 2) / 2
    )
    energy = sp.expand(_tidy(chassis + rear + front, time_angles))

    # 6 (first half). The lumped constants from the energy in the body velocities.
    v, w, th_d, ps_d, ph_d = sp.symbols(r"v w \dot{\theta} \dot{\psi} \dot{\varphi}", real=True)
    body = {
        qd[0]: v * sp.cos(qth) - w * sp.sin(qth),
        qd[1]: v * sp.sin(qth) + w * sp.cos(qth),
        qd[2]: th_d,
        qd[3]: ps_d,
        qd[4]: ph_d,
        qd[5]: (v - d * th_d) / ra,
        qd[6]: (v + d * th_d) / ra,
    }
    body_energy = sp.expand(_tidy(energy.subs(body), time_angles))
    lumped = {
        a: sp.expand(body_energy.diff(v, 2)),
        b: sp.expand(body_energy.diff(th_d, 2) / 2),
        c: sp.expand(-body_energy.diff(w, th_d)),
    }

    # 5. Lagrange-d'Alembert.
    forces = sp.Matrix([0, 0, 0, tau_psi, tau_phi, 0, 0])
    lagrange = sp.Matrix([energy.diff(qd[i]).diff(t) - energy.diff(q[i]) for i in range(7)])
    residual = S.T * (lagrange - forces)
    qdd_in_nu = qd_in_nu.diff(t)
    to_state = {
        qd[4].diff(t): phi_ddot,
        qd[3].diff(t): psi_ddot,
        qd[4]: phi_dot,
        qd[3]: psi_dot,
        qth: theta,
        qpsi: psi,
        qx: x,
        qy: y,
    }
    # Impose the constraints on accelerations first, then on velocities.
    accelerations = {qd[i].diff(t): qdd_in_nu[i] for i in (0, 1, 2, 5, 6)}
    velocities = {qd[i]: qd_in_nu[i] for i in (0, 1, 2, 5, 6)}
    projected = residual.subs(accelerations).subs(velocities).subs(velocities)
    projected = _tidy_matrix(projected.subs(to_state), (theta, psi))

    accel = sp.Matrix([phi_ddot, psi_ddot])
    mass_primitive = _tidy_matrix(projected.jacobian(accel), (psi,))
    torque = projected.jacobian(INPUT)
    if torque != -sp.eye(2):
        raise AssertionError(f"the torques should enter as tau; got {torque}")
    rest = _tidy_matrix(projected + INPUT - mass_primitive * accel, (psi,))

    # 6 (second half). Trade the primitive Mv and Igz for a and b.
    trade = sp.solve([sp.Eq(a, lumped[a]), sp.Eq(b, lumped[b])], [P["Mv"], P["Igz"]], dict=True)[0]
    mass = _tidy_matrix(mass_primitive.subs(trade), (psi,))
    coriolis = _tidy_matrix(rest.subs(trade), (psi,))
    return Derivation(
        q=q,
        A=A,
        constraint_names=constraint_names,
        S=S,
        nu=nu,
        kinetic_energy=energy,
        body_energy=body_energy,
        body_velocities=(v, w, th_d, ps_d, ph_d),
        lumped=lumped,
        generalized_forces=forces,
        projected=projected,
        mass_matrix_primitive=mass_primitive,
        mass_matrix=mass,
        coriolis_vector=coriolis,
    )


@cache
def derived_equations() -> EquationsOfMotion:
    """The equations of motion as derived by :func:`derive`, in ``a`` and ``b``."""
    result = derive()
    return EquationsOfMotion(result.mass_matrix, result.coriolis_vector)


@cache
def report_equations() -> EquationsOfMotion:
    """The report's printed equations of motion, in the same form.

    ``tau_phi = (a rp^2 cos^2 psi + b (rp/L)^2 sin^2 psi + Ipy) phi'' - Ipz (rp/L) sin psi psi''
    + (b (rp/L)^2 - a rp^2) phi' psi' sin psi cos psi`` and
    ``tau_psi = -Ipz (rp/L) sin psi phi'' + Ipz psi'' - Ipz (rp/L) phi' psi' cos psi``.
    """
    rp, L, Ipy, Ipz = P["rp"], P["L"], P["Ipy"], P["Ipz"]
    s, co = sp.sin(psi), sp.cos(psi)
    k = rp / L
    mass = sp.Matrix(
        [
            [a * rp**2 * co**2 + b * k**2 * s**2 + Ipy, -Ipz * k * s],
            [-Ipz * k * s, Ipz],
        ]
    )
    coriolis = sp.Matrix(
        [
            (b * k**2 - a * rp**2) * phi_dot * psi_dot * s * co,
            -Ipz * k * phi_dot * psi_dot * co,
        ]
    )
    return EquationsOfMotion(mass, coriolis)


def equations(variant: str = "derived") -> EquationsOfMotion:
    """The equations of motion of one variant.

    Parameters
    ----------
    variant : {"derived", "report"}
        ``"derived"``: from :func:`derive`; ``"report"``: as the report prints them.

    Raises
    ------
    ValueError
        If ``variant`` is neither.
    """
    if variant == "derived":
        return derived_equations()
    if variant == "report":
        return report_equations()
    raise ValueError(f"variant must be 'derived' or 'report', got {variant!r}")


@cache
def physical_kinetic_energy() -> sp.Expr:
    """The true kinetic energy in the state symbols, in ``a``, ``b``, ``Ipy``, ``Ipz``."""
    return derived_equations().kinetic_energy()


@cache
def state_derivative(variant: str = "derived") -> sp.Matrix:
    """``f(x, u)``, the six-state right-hand side of one variant."""
    return equations(variant).state_derivative()


#: The softening length of the lidar range, as a symbol.
epsilon = sp.Symbol("epsilon", positive=True)


@cache
def measurement_model(softening: sp.Expr = epsilon) -> dict:
    """The four sensors' noise-free outputs in the state symbols, by sensor name.

    The lidar range is ``d_a = sqrt(x^2 + y^2 + epsilon^2)``: the softening ``epsilon``
    keeps the range and its Jacobian smooth and finite at the origin, where the vehicle
    starts (the exact range has no derivative there). :mod:`agv.model` sets epsilon.
    """
    return {
        "phi_dot": phi_dot,
        "psi": psi,
        "x": x,
        "d_a": sp.sqrt(x**2 + y**2 + softening**2),
    }


def difference_from_report() -> sp.Matrix:
    """Derived minus printed torques ``tau``, simplified: where the report differs."""
    diff = derived_equations().torques() - report_equations().torques()
    return _tidy_matrix(diff, (psi,)).applyfunc(sp.factor)
