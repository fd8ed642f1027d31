"""The derivation: constraints, energy, and the equations against an independent one."""

import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me

from agv import symbolic as sym
from agv.params import VehicleParams


@pytest.fixture(scope="module")
def derivation():
    return sym.derive()


def _numeric_primitives(rng):
    """Random positive values for the primitive parameters (not the forklift's)."""
    return {symbol: rng.uniform(0.2, 2.0) for symbol in sym.P.values()}


def test_null_space_satisfies_every_constraint(derivation):
    product = (derivation.A * derivation.S).applyfunc(sp.simplify)
    assert product == sp.zeros(5, 2)
    assert derivation.S.shape == (7, 2)


@pytest.mark.parametrize("chassis_position", ["report", "own-centre"])
def test_lumped_constants_equal_the_reports_definitions(derivation, chassis_position):
    # The report's a, b, c (SPEC.md) against the coefficients read off the energy, with the
    # chassis mass wherever VehicleParams puts it.
    p = VehicleParams(chassis_position=chassis_position)
    values = {sym.P[name]: value for name, value in p.primitive_values().items()}
    for constant, expected in ((sym.a, p.a), (sym.b, p.b), (sym.c, p.c)):
        assert float(derivation.lumped[constant].subs(values)) == pytest.approx(expected, 1e-14)


def test_the_first_moment_c_drops_out_once_the_front_axle_cannot_slip(derivation):
    v, w = derivation.body_velocities[:2]
    assert derivation.body_energy.diff(w).subs(w, 0) != 0  # c appears while w is free
    constrained = derivation.body_energy.subs(w, 0)
    for constant in (sym.c,):
        assert constant not in constrained.free_symbols
    eom = sym.derived_equations()
    assert sym.c not in (eom.mass_matrix.free_symbols | eom.coriolis_vector.free_symbols)
    assert v in constrained.free_symbols


def test_derived_equations_differ_from_the_report_by_b_in_place_of_2b():
    # SPEC.md, check 1: the tau_psi equation as printed, the tau_phi one with 2b for b.
    k = sym.P["rp"] / sym.P["L"]
    s, c = sp.sin(sym.psi), sp.cos(sym.psi)
    missing = sym.b * k**2 * (s**2 * sym.phi_ddot + s * c * sym.phi_dot * sym.psi_dot)
    difference = sym.difference_from_report()
    assert sp.simplify(difference[0] - missing) == 0
    assert sp.simplify(difference[1]) == 0


def _kane_equations():
    """The same vehicle by Kane's method, built from frames, points and contact velocities."""
    q = me.dynamicsymbols("qx qy qth qpsi qphi qa1 qa2")
    u = me.dynamicsymbols("ux uy uth upsi uphi ua1 ua2")
    Mv, ma, mp, L, d, lG, ra, rp = (
        sym.P[k] for k in ("Mv", "ma", "mp", "L", "d", "lG", "ra", "rp")
    )
    Iaz, Ipz, Iay, Ipy, Igz = (sym.P[k] for k in ("Iaz", "Ipz", "Iay", "Ipy", "Igz"))
    N = me.ReferenceFrame("N")
    chassis = N.orientnew("C", "Axis", (q[2], N.z))
    fork = chassis.orientnew("K", "Axis", (q[3], chassis.z))
    rear = fork.orientnew("R", "Axis", (q[4], fork.y))
    left = chassis.orientnew("A1", "Axis", (q[5], chassis.y))
    right = chassis.orientnew("A2", "Axis", (q[6], chassis.y))
    chassis.set_ang_vel(N, u[2] * N.z)
    fork.set_ang_vel(chassis, u[3] * chassis.z)
    rear.set_ang_vel(fork, u[4] * fork.y)
    left.set_ang_vel(chassis, u[5] * chassis.y)
    right.set_ang_vel(chassis, u[6] * chassis.y)

    origin = me.Point("O")
    origin.set_vel(N, u[0] * N.x + u[1] * N.y)
    centre = origin.locatenew("G", -lG * chassis.x)
    hub = origin.locatenew("P", -L * chassis.x)
    hub_left = origin.locatenew("F1", d * chassis.y)
    hub_right = origin.locatenew("F2", -d * chassis.y)
    for point in (centre, hub, hub_left, hub_right):
        point.v2pt_theory(origin, N, chassis)

    def contact_velocity(hub_point, wheel, radius):
        contact = hub_point.locatenew("contact", -radius * N.z)
        return contact.v2pt_theory(hub_point, N, wheel)

    rear_contact = contact_velocity(hub, rear, rp)
    constraints = [
        origin.vel(N).dot(chassis.y),
        rear_contact.dot(fork.x),
        rear_contact.dot(fork.y),
        contact_velocity(hub_left, left, ra).dot(chassis.x),
        contact_velocity(hub_right, right, ra).dot(chassis.x),
    ]
    bodies = [
        me.RigidBody("chassis", centre, chassis, Mv, (me.inertia(chassis, 1, 1, Igz), centre)),
        me.RigidBody("rear", hub, rear, mp, (me.inertia(fork, Ipz, Ipy, Ipz), hub)),
        me.RigidBody("left", hub_left, left, ma, (me.inertia(chassis, Iaz, Iay, Iaz), hub_left)),
        me.RigidBody(
            "right", hub_right, right, ma, (me.inertia(chassis, Iaz, Iay, Iaz), hub_right)
        ),
    ]
    loads = [
        (rear, sym.tau_phi * fork.y + sym.tau_psi * N.z),
        (chassis, -sym.tau_phi * fork.y - sym.tau_psi * N.z),
    ]
    kane = me.KanesMethod(
        N,
        q_ind=q,
        u_ind=[u[4], u[3]],
        kd_eqs=[qi.diff() - ui for qi, ui in zip(q, u, strict=True)],
        u_dependent=[u[0], u[1], u[2], u[5], u[6]],
        velocity_constraints=constraints,
    )
    active, inertial = kane.kanes_equations(bodies, loads)
    # Impose the constraints on the dependent speeds and on their derivatives.
    dependent = sp.solve(constraints, [u[0], u[1], u[2], u[5], u[6]], dict=True)[0]
    time = me.dynamicsymbols._t
    kinematic = {qi.diff(time): ui for qi, ui in zip(q, u, strict=True)}
    rates = {ud.diff(time): e.diff(time).subs(kinematic) for ud, e in dependent.items()}
    equations = (active + inertial).subs(rates).subs(dependent)
    to_state = {
        u[4].diff(time): sym.phi_ddot,
        u[3].diff(time): sym.psi_ddot,
        u[4]: sym.phi_dot,
        u[3]: sym.psi_dot,
        q[2]: sym.theta,
        q[3]: sym.psi,
    }
    return equations.subs(to_state)  # Kane: F_r + F_r* = tau - M nu' - C nu = 0


def test_derived_equations_match_kanes_method_computed_independently(derivation):
    kane = _kane_equations()
    rng = np.random.default_rng(1)
    symbols = [sym.psi, sym.theta, sym.phi_dot, sym.psi_dot, sym.phi_ddot, sym.psi_ddot]
    symbols += [sym.tau_phi, sym.tau_psi]
    for _ in range(5):
        values = _numeric_primitives(rng) | {s: rng.uniform(-2, 2) for s in symbols}
        ours = np.array(derivation.projected.subs(values).evalf(), dtype=float)
        theirs = np.array(kane.subs(values).evalf(), dtype=float)
        assert np.abs(ours).max() > 1e-3  # a random point is not a solution
        np.testing.assert_allclose(ours, -theirs, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("variant", ["derived", "report"])
def test_each_variant_keeps_the_balance_of_its_own_energy(variant):
    # d/dt (nu^T M nu / 2) = nu . tau along solutions, as an identity in psi, nu, tau.
    eom = sym.equations(variant)
    nu = sp.Matrix([sym.phi_dot, sym.psi_dot])
    energy = (nu.T * eom.mass_matrix * nu)[0] / 2
    nu_dot = eom.accelerations()
    rate = energy.diff(sym.psi) * sym.psi_dot + sum(
        energy.diff(n) * nd for n, nd in zip(nu, nu_dot, strict=True)
    )
    assert sp.simplify(rate - (nu.T * sym.INPUT)[0]) == 0


def test_report_equations_do_not_keep_the_physical_energy():
    eom = sym.report_equations()
    nu = sp.Matrix([sym.phi_dot, sym.psi_dot])
    energy = sym.physical_kinetic_energy()
    rate = energy.diff(sym.psi) * sym.psi_dot + sum(
        energy.diff(n) * nd for n, nd in zip(nu, eom.accelerations(), strict=True)
    )
    assert sp.simplify(rate - (nu.T * sym.INPUT)[0]) != 0


def test_unknown_variant_is_rejected():
    with pytest.raises(ValueError, match="variant"):
        sym.equations("matlab")


def test_the_projection_gives_the_mass_matrix_as_n_transpose_mq_n(derivation):
    # N^T M_q N from the Hessian of T in the seven velocities, against the matrix that
    # derive() reads off the projected equations' accelerations.
    assert sym.projected_mass_matrix() == derivation.mass_matrix_primitive
    # The constraint forces A^T mu drop out because A N = 0; the torques remain.
    assert derivation.S.T * derivation.generalized_forces == sym.INPUT


@pytest.mark.parametrize("variant", ["derived", "report"])
def test_power_residual_vanishes_for_equations_from_one_energy(variant):
    assert sym.equations(variant).power_residual() == 0


def test_power_residual_catches_a_mass_matrix_and_coriolis_terms_that_do_not_match():
    mixed = sym.EquationsOfMotion(
        sym.derived_equations().mass_matrix, sym.report_equations().coriolis_vector
    )
    assert sp.simplify(mixed.power_residual()) != 0


def test_no_constraint_is_integrable_alone_but_the_front_wheels_difference_is():
    structure = sym.constraint_structure()
    assert structure.integrable == (False,) * 5
    theta, phi_a1, phi_a2 = (structure.coordinates[i] for i in (2, 5, 6))
    d, ra = sym.P["d"], sym.P["ra"]
    # The integral, differentiated, gives the form back; it is 2 d theta + r_A (phi_A1 - phi_A2).
    h = structure.holonomic_integral
    gradient = sp.Matrix([[h.diff(coordinate) for coordinate in structure.coordinates]])
    assert gradient == structure.holonomic_form
    assert sp.expand(h - (2 * d * theta + ra * (phi_a1 - phi_a2))) == 0


def test_admissible_fields_span_six_directions_everywhere_and_respect_the_integral():
    structure = sym.constraint_structure()
    q = structure.coordinates
    gradient = structure.holonomic_form
    for field in structure.fields:
        assert sp.simplify((gradient * field)[0]) == 0  # tangent to h = const
    # The two determinants, one with cos psi and one with sin psi, never vanish together;
    # checked numerically at random points, independently of their factored form.
    rng = np.random.default_rng(3)
    columns = sp.Matrix.hstack(*structure.fields)
    for psi in (0.0, np.pi / 2, rng.uniform(-np.pi, np.pi)):
        values = _numeric_primitives(rng) | dict(zip(q, rng.uniform(-2, 2, 7), strict=True))
        values[q[3]] = psi
        numeric = np.array(columns.subs(values).evalf(), dtype=float)
        assert np.linalg.matrix_rank(numeric, tol=1e-9) == 6


def test_the_halved_yaw_energy_gives_the_printed_equations_and_is_indefinite():
    # Along admissible motions it is the printed equations' own energy ...
    constrained = sym.on_admissible_motions(sym.halved_yaw_energy())
    assert sp.simplify(constrained - sym.report_equations().kinetic_energy()) == 0
    # ... while the derived energy gives the derived one ...
    derived = sym.on_admissible_motions(sym.derive().body_energy)
    assert sp.simplify(derived - sym.derived_equations().kinetic_energy()) == 0
    # ... and over all body velocities, with the forklift's parameters, it is indefinite,
    # while the derived energy is positive definite.
    p = VehicleParams()
    values = {sym.P[name]: value for name, value in p.primitive_values().items()}
    for energy, positive in ((sym.derive().body_energy, True), (sym.halved_yaw_energy(), False)):
        hessian = np.array(sym.body_mass_matrix(energy).subs(values).evalf(), dtype=float)
        assert (np.linalg.eigvalsh(hessian).min() > 0) == positive
    # The sideways-and-yaw block [[m, -c], [-c, b]] shows why: b < c^2 / m.
    assert p.b < p.c**2 / p.total_mass


def test_collected_form_is_equal_and_shorter():
    eom = sym.derived_equations()
    entry = eom.mass_matrix[0, 0]
    tidy = sym.collected(entry, [sym.a, sym.b, sym.P["Ipy"]])
    assert sp.simplify(tidy - entry) == 0
    assert tidy.has(sp.sin(sym.psi) ** 2) and tidy.has(sp.cos(sym.psi) ** 2)
