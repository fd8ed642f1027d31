"""The numeric model: Jacobians against finite differences, known motions, bad input."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from agv import model
from agv.params import VehicleParams

VARIANTS = ["derived", "report"]
METHODS = ["euler", "rk4"]


def random_states(rng, count):
    scale = np.array([5.0, 5.0, np.pi, 1.2, 1.0, 10.0])
    return rng.uniform(-1, 1, size=(count, 6)) * scale


def central_difference(function, point, step):
    """d function / d point by central differences, columns along the point's axis."""
    columns = []
    for i in range(point.size):
        delta = np.zeros_like(point)
        delta[i] = step
        columns.append((function(point + delta) - function(point - delta)) / (2 * step))
    return np.stack(columns, axis=-1)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("method", METHODS)
def test_step_jacobians_match_finite_differences(variant, method, seed):
    rng = np.random.default_rng(seed)
    x = random_states(rng, 1)[0]
    u = rng.uniform(-10, 10, size=2)
    w = rng.normal(scale=[0.06, 0.001])
    dt = 0.05
    F, D = model.step_jacobians(x, u, w, dt, method=method, variant=variant)
    F_fd = central_difference(
        lambda s: model.discrete_step(s, u, w, dt, method=method, variant=variant), x, 1e-6
    )
    D_fd = central_difference(
        lambda n: model.discrete_step(x, u, n, dt, method=method, variant=variant), w, 1e-6
    )
    np.testing.assert_allclose(F, F_fd, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(D, D_fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("variant", VARIANTS)
def test_continuous_jacobians_match_finite_differences(variant, seed):
    rng = np.random.default_rng(seed)
    x = random_states(rng, 1)[0]
    u = rng.uniform(-10, 10, size=2)
    A, B = model.continuous_jacobians(x, u, variant=variant)
    A_fd = central_difference(lambda s: model.continuous_dynamics(s, u, variant=variant), x, 1e-6)
    B_fd = central_difference(lambda v: model.continuous_dynamics(x, v, variant=variant), u, 1e-6)
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(B, B_fd, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize(
    "position",
    [(0.0, 0.0), (1e-4, -2e-4), (2e-3, 1e-3), (3.0, -4.0)],
    ids=["origin", "near-origin", "millimetres", "far"],
)
def test_measurement_jacobian_matches_finite_differences_including_the_origin(position):
    rng = np.random.default_rng(4)
    x = np.concatenate([position, rng.normal(size=4)])
    names = list(model.SENSOR_NAMES)
    H = model.measurement_jacobian(x, names)
    H_fd = central_difference(lambda s: model.measure(s, names), x, 1e-7)
    assert np.all(np.isfinite(H))
    np.testing.assert_allclose(H, H_fd, rtol=1e-6, atol=1e-6)


def test_range_is_the_distance_up_to_the_softening():
    rng = np.random.default_rng(5)
    x = random_states(rng, 50)
    distance = np.hypot(x[:, 0], x[:, 1])
    d_a = model.measure(x, ["d_a"])[:, 0]
    assert np.all(d_a >= distance)
    assert np.all(d_a - distance <= model.RANGE_SOFTENING)
    assert model.measure(np.zeros(6), ["d_a"])[0] == pytest.approx(model.RANGE_SOFTENING)
    # The other sensors read a state component each.
    np.testing.assert_array_equal(model.measure(x, ["phi_dot", "psi", "x"]), x[:, [5, 3, 0]])


def test_everything_broadcasts_over_leading_axes():
    rng = np.random.default_rng(6)
    x = random_states(rng, 12).reshape(3, 4, 6)
    u = np.array([10.0, 0.05])
    w = np.zeros(2)
    f = model.continuous_dynamics(x, u)
    F, D = model.step_jacobians(x, u, w, 0.05, method="rk4")
    H = model.measurement_jacobian(x, ["d_a", "x"])
    assert f.shape == (3, 4, 6) and F.shape == (3, 4, 6, 6) and D.shape == (3, 4, 6, 2)
    assert H.shape == (3, 4, 2, 6) and model.kinetic_energy(x).shape == (3, 4)
    for i in range(3):
        for j in range(4):
            np.testing.assert_allclose(f[i, j], model.continuous_dynamics(x[i, j], u))
            np.testing.assert_allclose(
                F[i, j], model.step_jacobians(x[i, j], u, w, 0.05, method="rk4")[0]
            )


@pytest.mark.parametrize("variant", VARIANTS)
def test_mass_matrix_is_symmetric_positive_definite(variant):
    psi = np.linspace(-np.pi, np.pi, 73)
    x = np.zeros((psi.size, 6))
    x[:, 3] = psi
    for params in (VehicleParams(), VehicleParams(wheel_inertia="disc")):
        M = model.mass_matrix(x, params, variant)
        np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))
        assert np.all(np.linalg.eigvalsh(M) > 0)


def test_straight_line_accelerations_match_the_hand_solution():
    # At psi = 0 both variants reduce to (a rp^2 + Ipy) phi'' = tau_phi and
    # Ipz psi'' = tau_psi + Ipz (rp / L) phi' psi' (SPEC.md's equations with psi = 0).
    p = VehicleParams()
    x = np.array([0.3, -0.2, 0.4, 0.0, 0.1, 2.0])
    u = np.array([10.0, 0.05])
    for variant in VARIANTS:
        f = model.continuous_dynamics(x, u, p, variant)
        assert f[5] == pytest.approx(10.0 / (p.a * p.rp**2 + p.Ipy), rel=1e-12)
        assert f[4] == pytest.approx((0.05 + p.Ipz * p.rp / p.L * 2.0 * 0.1) / p.Ipz, rel=1e-12)
        np.testing.assert_allclose(
            f[:4], [p.rp * 2.0 * np.cos(0.4), p.rp * 2.0 * np.sin(0.4), 0, 0.1]
        )


def test_kinetic_energy_is_the_sum_over_the_bodies():
    # Recomputed here body by body from the kinematics, with the primitive parameters.
    p = VehicleParams()
    rng = np.random.default_rng(8)
    for x in random_states(rng, 10):
        psi, psi_dot, phi_dot = x[3], x[4], x[5]
        v = p.rp * phi_dot * np.cos(psi)  # front axle midpoint, along the chassis
        omega = -p.rp * phi_dot * np.sin(psi) / p.L
        chassis = p.Mv * (v**2 + (p.l * omega) ** 2) / 2 + p.Igz * omega**2 / 2
        rear = p.mp * (p.rp * phi_dot) ** 2 / 2 + p.Ipz * (omega + psi_dot) ** 2 / 2
        rear += p.Ipy * phi_dot**2 / 2
        front = sum(
            p.ma * ((v + sign * p.d * omega) ** 2 + 0.0) / 2
            + p.Iaz * omega**2 / 2
            + p.Iay * ((v + sign * p.d * omega) / p.ra) ** 2 / 2
            for sign in (-1, 1)
        )
        assert model.kinetic_energy(x, p) == pytest.approx(chassis + rear + front, rel=1e-12)


@pytest.mark.parametrize("method, order", [("euler", 1), ("rk4", 4)])
def test_discrete_step_converges_at_its_order(method, order):
    x = np.array([0.5, 0.2, 0.3, 0.4, 0.5, 3.0])
    u = np.array([10.0, 0.05])
    w = np.zeros(2)
    horizon = 0.4

    def rhs(_, state):
        return model.continuous_dynamics(state, u)

    exact = solve_ivp(rhs, (0, horizon), x, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    errors = []
    for steps in (8, 16):
        state = x
        for _ in range(steps):
            state = model.discrete_step(state, u, w, horizon / steps, method=method)
        errors.append(np.abs(state - exact).max())
    assert np.log2(errors[0] / errors[1]) == pytest.approx(order, abs=0.3)


def test_bad_input_gets_a_clear_error():
    x, u, w = np.zeros(6), np.zeros(2), np.zeros(2)
    with pytest.raises(ValueError, match="x must have shape"):
        model.continuous_dynamics(np.zeros(5), u)
    with pytest.raises(ValueError, match="u must have shape"):
        model.continuous_dynamics(x, np.zeros(3))
    with pytest.raises(ValueError, match="w must have shape"):
        model.discrete_step(x, u, np.zeros(1), 0.05)
    with pytest.raises(ValueError, match="variant"):
        model.continuous_dynamics(x, u, variant="simulink")
    with pytest.raises(ValueError, match="method"):
        model.discrete_step(x, u, w, 0.05, method="heun")
    for dt in (0.0, -0.05, np.nan):
        with pytest.raises(ValueError, match="dt"):
            model.step_jacobians(x, u, w, dt)
    with pytest.raises(ValueError, match="sensor_names"):
        model.measure(x, ["compass"])
    with pytest.raises(TypeError, match="sensor_names"):
        model.measure(x, "psi")
    with pytest.raises(TypeError, match="params"):
        model.continuous_dynamics(x, u, params={"Mv": 352})


@pytest.mark.parametrize("method", METHODS)
def test_single_state_and_stacked_paths_agree(method):
    """One state goes through generated math code, a stack through numpy: same numbers."""
    rng = np.random.default_rng(7)
    x = random_states(rng, 3)
    u = rng.uniform(-10, 10, size=(3, 2))
    w = np.zeros(2)
    stacked = model.step_jacobians(x, u, w, 0.03, method=method)
    for i in range(3):
        single = model.step_jacobians(x[i], u[i], w, 0.03, method=method)
        for a, b in zip(single, stacked, strict=True):
            np.testing.assert_allclose(a, b[i], rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(
            model.discrete_step(x[i], u[i], w, 0.03, method=method),
            model.discrete_step(x, u, w, 0.03, method=method)[i],
            rtol=1e-12,
            atol=1e-13,
        )


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_ipy_slip_is_a_steering_torque_of_the_wrong_coriolis_term(variant):
    """The EKF listing's Ipy where Ipz belongs, seen as an extra steering torque
    (Ipy - Ipz) (rp/L) phi_dot psi_dot cos(psi)."""
    p = VehicleParams()
    rng = np.random.default_rng(8)
    x = random_states(rng, 5)
    u = rng.uniform(-10, 10, size=(5, 2))
    slipped = model.Dynamics(p, variant, ipy_slip=True).f(x, u)
    extra = (p.Ipy - p.Ipz) * p.rp / p.L * x[:, 5] * x[:, 4] * np.cos(x[:, 3])
    torque = u + np.stack([np.zeros(5), extra], axis=-1)
    np.testing.assert_allclose(slipped, model.Dynamics(p, variant).f(x, torque), rtol=1e-12)
    assert not np.allclose(slipped, model.Dynamics(p, variant).f(x, u))
