"""The equations of motion of the AGV, derived in sympy from first principles.

The derivation follows the steps of the book's first chapter:

1. generalised coordinates ``q = (x, y, theta, psi, phi, phi_A1, phi_A2)``: the pose of the
   front axle midpoint, the steering angle, the spin of the rear wheel and of the two
   front wheels;
2. five constraints ``A(q) q' = 0``, linear in the velocities: the front axle does not slip
   sideways, the rear wheel rolls without slipping and without sideways slip, the front
   wheels roll (four of them are nonholonomic, one combination is holonomic: see
   :func:`constraint_structure`);
3. their null space ``q' = N(q) nu`` with the independent speeds ``nu = (phi', psi')``
   (the field :attr:`Derivation.S` holds ``N``);
4. the kinetic energy of the chassis and of the three wheels (translation, spin, yaw);
5. Lagrange-d'Alembert: the Euler-Lagrange expressions projected onto the null space,
   ``N^T (d/dt dT/dq' - dT/dq - Gamma) = 0``, which gives ``M(psi) nu' + C(psi, nu) nu = tau``;
6. the report's constants ``a``, ``b`` and ``c`` read off the kinetic energy written in the
   body velocities, and the equations rewritten in them.

The report's printed equations (:func:`report_equations`) are kept beside the derived ones
so that the two can be compared term by term, with the energy they keep
(:func:`halved_yaw_energy`). Everything is computed once per process and cached. The
symbols print in the book's notation: capital subscripts (``M_V``, ``I_{Pz}``), ``l_G``
for where the chassis mass sits, ``v_parallel``, ``v_perp`` for the body velocities and
``rho_0`` for the lidar's softening length.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

#: Names of the primitive parameters, as in :class:`agv.params.VehicleParams`.
PRIMITIVE_NAMES = ("Mv", "ma", "mp", "L", "d", "lG", "ra", "rp", "Iaz", "Ipz", "Iay", "Ipy", "Igz")
_PRIMITIVE_LATEX = (
    "M_V", "m_A", "m_P", "L", "d", "l_G", "r_A", "r_P", "I_Az", "I_Pz", "I_Ay", "I_Py", "I_Gz",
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
        Null-space basis, the book's ``N(q)``: ``q' = N(q) nu`` with ``nu = (phi', psi')``.
    nu : sympy.Matrix
        The independent speeds ``(phi', psi')`` as functions of ``t``.
    kinetic_energy : sympy.Expr
        Kinetic energy of the chassis and the three wheels in ``q`` and ``q'``.
    body_energy : sympy.Expr
        The same energy in the body velocities ``(v_par, v_perp, theta', psi', phi')`` of the
        front axle midpoint (``v_par`` along the chassis, ``v_perp`` sideways), once the
        front wheels' spins are replaced by their rolling constraints and before the front
        axle's no-slip constraint ``v_perp = 0`` is imposed.
    body_velocities : tuple of sympy.Symbol
        ``(v_par, v_perp, theta', psi', phi')``.
    lumped : dict
        ``{a: ..., b: ..., c: ...}`` read off ``body_energy``: ``a = d2T/dv_par2``,
        ``b = (1/2) d2T/dtheta'2`` (so that ``T`` holds ``b theta'^2``),
        ``c = -d2T/dv_perp dtheta'``.
    generalized_forces : sympy.Matrix
        The book's ``Gamma``: the torques' virtual work per coordinate.
    projected : sympy.Matrix
        ``N^T (d/dt dT/dq' - dT/dq - Gamma)`` with the constraints imposed, in the state
        symbols: the two equations of motion, each equal to zero.
    mass_matrix_primitive : sympy.Matrix
        ``M(psi)`` in the primitive parameters.
    mass_matrix, coriolis_vector : sympy.Matrix
        ``M(psi)`` and ``C(psi, nu) nu`` in ``a``, ``b``, ``Ipy``, ``Ipz``, ``rp``, ``L``.
    trade : dict
        ``{Mv: ..., Igz: ...}``: the two primitive parameters that ``a`` and ``b`` replace,
        written in ``a``, ``b`` and the others.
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
    trade: dict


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

    def power_residual(self) -> sp.Expr:
        """``nu^T (dM/dt nu / 2 - C nu)``, simplified.

        Along any solution ``d/dt (nu^T M nu / 2) = nu^T tau`` plus this residual, since
        ``M nu' = tau - C nu``. It is zero, for every ``M`` and ``C`` that come from one
        kinetic energy, because Lagrange's equations make ``dM/dt - 2 C`` skew on ``nu``:
        so the energy balance tests that identity, not the energy itself.
        """
        nu = sp.Matrix([phi_dot, psi_dot])
        m_dot = self.mass_matrix.diff(psi) * psi_dot
        residual = (nu.T * m_dot * nu)[0] / 2 - (nu.T * self.coriolis_vector)[0]
        return _tidy(residual, (psi,))


def _planar(angle: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """Unit vectors along and to the left of a heading ``angle``."""
    return (
        sp.Matrix([sp.cos(angle), sp.sin(angle)]),
        sp.Matrix([-sp.sin(angle), sp.cos(angle)]),
    )


def _half_square(vector: sp.Matrix) -> sp.Expr:
    return (vector.T * vector)[0] / 2


def _tidy(expr: sp.Expr, angles: tuple[sp.Expr, ...], eliminate: str = "sin") -> sp.Expr:
    """Simplify a rational expression in sines and cosines of ``angles``.

    Sines and cosines of sums are expanded, then numerator and denominator are reduced
    modulo ``sin^2 + cos^2 = 1`` (a polynomial remainder, exact and much faster than
    :func:`sympy.simplify` on these expressions) and the fraction is cancelled. The
    remainder leaves at most the first power of the function named by ``eliminate``
    (``"sin"`` or ``"cos"``).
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
            variable = sin_symbol if eliminate == "sin" else cos_symbol
            part = sp.rem(part, sin_symbol**2 + cos_symbol**2 - 1, variable)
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
    Mv, ma, mp, L, d, lG, ra, rp = (P[k] for k in ("Mv", "ma", "mp", "L", "d", "lG", "ra", "rp"))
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
        "G": origin - lG * along,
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
    v_par, v_perp, th_d, ps_d, ph_d = sp.symbols(
        r"v_\parallel v_\perp \dot{\theta} \dot{\psi} \dot{\varphi}", real=True
    )
    body = {
        qd[0]: v_par * sp.cos(qth) - v_perp * sp.sin(qth),
        qd[1]: v_par * sp.sin(qth) + v_perp * sp.cos(qth),
        qd[2]: th_d,
        qd[3]: ps_d,
        qd[4]: ph_d,
        qd[5]: (v_par - d * th_d) / ra,
        qd[6]: (v_par + d * th_d) / ra,
    }
    body_energy = sp.expand(_tidy(energy.subs(body), time_angles))
    lumped = {
        a: sp.expand(body_energy.diff(v_par, 2)),
        b: sp.expand(body_energy.diff(th_d, 2) / 2),
        c: sp.expand(-body_energy.diff(v_perp, th_d)),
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
        body_velocities=(v_par, v_perp, th_d, ps_d, ph_d),
        lumped=lumped,
        generalized_forces=forces,
        projected=projected,
        mass_matrix_primitive=mass_primitive,
        mass_matrix=mass,
        coriolis_vector=coriolis,
        trade=trade,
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


#: The softening length of the lidar range, as a symbol (the book's ``rho_0``).
epsilon = sp.Symbol("rho_0", positive=True)


@cache
def measurement_model(softening: sp.Expr = epsilon) -> dict:
    """The four sensors' noise-free outputs in the state symbols, by sensor name.

    The lidar range (the sensor ``"d_a"``, the book's ``rho``) is
    ``sqrt(x^2 + y^2 + rho_0^2)``: the softening length ``rho_0`` (:data:`epsilon`) keeps
    the range and its Jacobian smooth and finite at the origin, where the vehicle starts
    (the exact range has no derivative there). :mod:`agv.model` sets it.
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


def collected(expr: sp.Expr, keys: list) -> sp.Expr:
    """``expr`` written as a sum over ``keys``, each coefficient in its shortest form.

    For the page, not for computing: the coefficient of each key (a symbol or a product
    of symbols) is reduced modulo ``sin^2 psi + cos^2 psi = 1`` keeping either squares of
    sines or squares of cosines, whichever is shorter, and factored, so that
    ``2 b r_P^2 (1 - cos^2 psi) / L^2`` prints as ``2 b r_P^2 sin^2 psi / L^2``. The
    result equals ``expr``.

    Parameters
    ----------
    expr : sympy.Expr
        A polynomial in ``keys``.
    keys : list
        Symbols or monomials to collect on; terms free of them form one more coefficient.
    """
    parts = sp.collect(sp.expand(expr), keys, evaluate=False)

    def shortest(coefficient: sp.Expr) -> sp.Expr:
        forms = [sp.factor(_tidy(coefficient, (psi,), way)) for way in ("sin", "cos")]
        return min(forms, key=sp.count_ops)

    return sp.Add(*(key * shortest(coefficient) for key, coefficient in parts.items()))


def projected_mass_matrix() -> sp.Matrix:
    """``N^T M_q N``: the mass matrix of the seven coordinates projected on the admissible ones.

    ``M_q`` is the Hessian of the kinetic energy in the seven velocities ``q'``; with
    ``q' = N nu`` the kinetic energy is ``nu^T (N^T M_q N) nu / 2``, and the projected
    Euler-Lagrange equations have this matrix in front of ``nu'``. In the state symbols
    and the primitive parameters, to compare with :attr:`Derivation.mass_matrix_primitive`.
    """
    result = derive()
    velocities = result.q.diff(t)
    hessian = sp.hessian(result.kinetic_energy, velocities)
    projected = result.S.T * hessian * result.S
    to_state = {result.q[2]: theta, result.q[3]: psi}
    return _tidy_matrix(projected.subs(to_state), (theta, psi))


@dataclass(frozen=True)
class ConstraintStructure:
    """Which of the five velocity constraints can be integrated, and where the vehicle can go.

    A constraint ``a(q) . q' = 0`` is a one-form ``gamma = a . dq`` set to zero. It is
    holonomic (equivalent to ``h(q) = const`` for some ``h``) exactly when it is integrable,
    and by Frobenius's theorem a single one-form is integrable if and only if
    ``gamma ^ d gamma = 0``. For the set of five, the admissible velocities ``q' = N nu``
    and their Lie brackets span the directions the vehicle can move in; their rank is
    ``7 - (number of independent integrable combinations)``, and by Chow's theorem the
    vehicle can reach every configuration on the level set of those combinations.

    Attributes
    ----------
    coordinates : sympy.Matrix, shape (7, 1)
        ``q`` as plain symbols.
    one_forms : sympy.Matrix, shape (5, 7)
        The rows of ``A(q)``: constraint ``i`` reads ``one_forms[i, :] . q' = 0``.
    obstructions : tuple of tuple of sympy.Expr
        For each constraint alone, the non-zero components ``(gamma ^ d gamma)_{ijk}``,
        ``i < j < k``; empty if (and only if) that constraint is integrable alone.
    holonomic_form : sympy.Matrix, shape (1, 7)
        The right front wheel's rolling constraint minus the left one's.
    holonomic_integral : sympy.Expr
        ``h(q)`` with ``dh = holonomic_form . dq`` and ``h(0) = 0``.
    field_names : tuple of str
        Names of :attr:`fields`, as LaTeX.
    fields : tuple of sympy.Matrix, shape (7, 1) each
        The columns ``g_phi``, ``g_psi`` of ``N`` and five of their Lie brackets,
        ``[f, g] = (dg/dq) f - (df/dq) g``.
    determinants : tuple of sympy.Expr
        The determinants of the first five fields with the sixth, then with the seventh,
        the row of ``varphi_A2`` left out: where either is not zero the fields span six
        directions. The first is proportional to ``cos psi``, the second to ``sin psi``.
    """

    coordinates: sp.Matrix
    one_forms: sp.Matrix
    obstructions: tuple[tuple[sp.Expr, ...], ...]
    holonomic_form: sp.Matrix
    holonomic_integral: sp.Expr
    field_names: tuple[str, ...]
    fields: tuple[sp.Matrix, ...]
    determinants: tuple[sp.Expr, sp.Expr]

    @property
    def integrable(self) -> tuple[bool, ...]:
        """Whether each constraint, alone, is integrable."""
        return tuple(not components for components in self.obstructions)


def _frobenius_obstruction(form: sp.Matrix, q: sp.Matrix) -> tuple[sp.Expr, ...]:
    """Non-zero components of ``gamma ^ d gamma`` for ``gamma = form . dq``."""
    a = list(form)
    components = []
    for i, j, k in itertools.combinations(range(len(a)), 3):
        value = (
            a[i] * (a[k].diff(q[j]) - a[j].diff(q[k]))
            + a[j] * (a[i].diff(q[k]) - a[k].diff(q[i]))
            + a[k] * (a[j].diff(q[i]) - a[i].diff(q[j]))
        )
        value = sp.simplify(value)
        if value != 0:
            components.append(value)
    return tuple(components)


def _lie_bracket(f: sp.Matrix, g: sp.Matrix, q: sp.Matrix) -> sp.Matrix:
    return (g.jacobian(q) * f - f.jacobian(q) * g).applyfunc(sp.simplify)


@cache
def constraint_structure() -> ConstraintStructure:
    """Test the constraints for integrability: four are nonholonomic, one is holonomic.

    Returns
    -------
    ConstraintStructure
        Each constraint's Frobenius obstruction (each is non-zero: no constraint is
        integrable alone), the combination of the two front wheels' rolling constraints,
        ``2 d theta' + r_A (phi_A1' - phi_A2') = 0``, which is exact, with its integral, and
        the admissible fields with their brackets, whose determinants show that they span
        six of the seven directions everywhere.
    """
    result = derive()
    q = sp.Matrix(sp.symbols("x y theta psi varphi varphi_A1 varphi_A2", real=True))
    plain = dict(zip(result.q, q, strict=True))
    forms = result.A.subs(plain).applyfunc(sp.trigsimp)
    holonomic = forms[4, :] - forms[3, :]
    if sp.simplify(holonomic.jacobian(q) - holonomic.jacobian(q).T) != sp.zeros(7, 7):
        raise AssertionError("the front wheels' combination should be a closed form")
    s = sp.Symbol("s")
    integral = sp.integrate((holonomic.subs(dict(zip(q, s * q, strict=True))) * q)[0], (s, 0, 1))
    g_phi, g_psi = result.S[:, 0].subs(plain), result.S[:, 1].subs(plain)
    bracket = _lie_bracket(g_phi, g_psi, q)
    sideways = _lie_bracket(g_phi, bracket, q)
    steered = _lie_bracket(g_psi, bracket, q)
    fields = (
        g_phi,
        g_psi,
        bracket,
        sideways,
        steered,
        _lie_bracket(bracket, sideways, q),
        _lie_bracket(g_phi, sideways, q),
    )
    g1, g2 = r"\mathbf{g}_\varphi", r"\mathbf{g}_\psi"
    names = (
        g1,
        g2,
        rf"[{g1}, {g2}]",
        rf"[{g1}, [{g1}, {g2}]]",
        rf"[{g2}, [{g1}, {g2}]]",
        rf"[[{g1}, {g2}], [{g1}, [{g1}, {g2}]]]",
        rf"[{g1}, [{g1}, [{g1}, {g2}]]]",
    )
    columns = sp.Matrix.hstack(*fields)[:6, :]
    determinants = tuple(
        sp.factor(sp.trigsimp(columns[:, [0, 1, 2, 3, 4, last]].det())) for last in (5, 6)
    )
    return ConstraintStructure(
        coordinates=q,
        one_forms=forms,
        obstructions=tuple(_frobenius_obstruction(forms[i, :], q) for i in range(5)),
        holonomic_form=holonomic,
        holonomic_integral=sp.expand(integral),
        field_names=names,
        fields=fields,
        determinants=determinants,
    )


@cache
def halved_yaw_energy() -> sp.Expr:
    """The kinetic energy whose constrained equations are the report's printed ones.

    The derived energy in the body velocities holds ``b theta'^2``; this one holds
    ``b theta'^2 / 2`` instead (``b`` in the primitive parameters), everything else kept.
    Along admissible motions it equals ``nu^T M_report nu / 2``
    (:func:`on_admissible_motions`); over all body velocities it need not be positive.
    """
    result = derive()
    yaw_rate = result.body_velocities[2]
    return sp.expand(result.body_energy - result.lumped[b] * yaw_rate**2 / 2)


def on_admissible_motions(energy: sp.Expr) -> sp.Expr:
    """An energy in the body velocities along admissible motions, in the state and a, b.

    Substitutes ``v_par = r_P phi' cos psi``, ``v_perp = 0`` and
    ``theta' = -r_P phi' sin psi / L`` (the constraints), then trades ``Mv`` and ``Igz`` for
    ``a`` and ``b`` as :func:`derive` does.
    """
    result = derive()
    v_par, v_perp, yaw_rate, steer_rate, spin_rate = result.body_velocities
    rp, L = P["rp"], P["L"]
    admissible = {
        v_par: rp * phi_dot * sp.cos(psi),
        v_perp: 0,
        yaw_rate: -rp * phi_dot * sp.sin(psi) / L,
        steer_rate: psi_dot,
        spin_rate: phi_dot,
    }
    qpsi = result.q[3]
    energy = energy.subs(qpsi, psi).subs(admissible).subs(result.trade)
    return sp.expand(_tidy(energy, (psi,)))


def body_mass_matrix(energy: sp.Expr) -> sp.Matrix:
    """The Hessian of a kinetic energy in the five body velocities, shape (5, 5).

    ``T = u^T H u / 2`` for ``u = (v_par, v_perp, theta', psi', phi')``: the energy is
    positive for every velocity if and only if ``H`` is positive definite.
    """
    return sp.hessian(energy, derive().body_velocities)
