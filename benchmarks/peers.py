"""Peers of the package's filters, assembled from filterpy: for the tests and the benchmarks.

Nothing here is part of :mod:`agv`; it is what a filterpy user would write to filter the
forklift's samples, so that :mod:`agv.filters` can be checked against it (``tests/``) and
timed beside it (``benchmarks/filter_speed.py``). Both import this one module (pytest finds
it through ``pythonpath`` in ``pyproject.toml``; a script in ``benchmarks/`` finds it beside
itself).

* :class:`Step`: one step of a filter, a prediction over pieces of constant nominal torque
  and a stacked update with the samples of one instant. The tests build the steps of the
  report's tick scheme themselves; :func:`steps_from_timeline` takes them from the
  package's event timeline, for the benchmarks.
* :class:`PeerModel`: the vehicle as a filterpy user hands it over, one state at a time:
  the discrete step ``f``, its Jacobians ``F`` and ``D``, ``h`` and ``H``.
  :func:`package_model` is made of the package's public functions;
  :func:`hand_model` of the equations of motion typed out in plain numpy, with
  forward-difference Jacobians.
* :func:`filterpy_ekf` and :func:`filterpy_ukf` drive filterpy's
  ``ExtendedKalmanFilter`` and ``UnscentedKalmanFilter`` over the steps.

The filters carry the input noise as the package's do (see :mod:`agv.filters.timeline`),
or, for the EKF on a grid where every step starts with fresh noise, as the report did:
a six-state filter with the process noise ``Q_k = D Q D^T``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter, MerweScaledSigmaPoints, UnscentedKalmanFilter
from numpy.typing import NDArray

from agv import model
from agv.filters.timeline import Timeline
from agv.params import VehicleParams

#: Indices of the angle states (theta, psi) and the sensors that measure an angle.
ANGLE_STATES = model.ANGLE_STATES
ANGLE_SENSORS = frozenset({"psi"})
STATE_SIZE = 6
NOISE_SIZE = 2

Array = NDArray[np.float64]
Pieces = tuple[tuple[float, Array], ...]


def wrap(angle: Array) -> Array:
    """Angles brought into ``(-pi, pi]`` through ``atan2(sin, cos)``."""
    return np.arctan2(np.sin(angle), np.cos(angle))


@dataclass(frozen=True, eq=False)
class Step:
    """One step of a peer filter.

    Attributes
    ----------
    pieces : tuple of (float, numpy.ndarray)
        The prediction into this step: durations, s, and nominal torques (2,), N m, held
        over each; empty for the first step, which has no prediction.
    fresh_noise : bool
        Whether a new grid step's input noise starts here.
    sensors : tuple of str
        The sensors of the samples used here (none: prediction only).
    values : numpy.ndarray, shape (len(sensors),)
        Their values.
    variances : numpy.ndarray, shape (len(sensors),)
        Their noise variances.
    """

    pieces: Pieces
    fresh_noise: bool
    sensors: tuple[str, ...]
    values: Array
    variances: Array


def steps_from_timeline(timeline: Timeline, values: Array) -> list[Step]:
    """The package's events (:func:`agv.filters.build_timeline`) as peer steps.

    Parameters
    ----------
    timeline : Timeline
        Events of one run.
    values : numpy.ndarray, shape (n,)
        The run's measurement values, in the stream's order.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or np.isnan(values).any():
        raise ValueError("the peers filter one run with no missing samples")
    return [
        Step(
            pieces=event.pieces,
            fresh_noise=event.fresh_noise,
            sensors=event.sensors,
            values=values[event.records],
            variances=event.variances,
        )
        for event in timeline.events
    ]


@dataclass(frozen=True, eq=False)
class PeerModel:
    """The vehicle as a peer filter sees it, for one state at a time.

    Attributes
    ----------
    step : callable
        ``step(x, u, w, h) -> x_next``: the state (6,) after ``h`` s with the torques
        ``u + w`` held.
    transition : callable
        ``transition(x, u, w, h) -> (x_next, F, D)``: the step and its Jacobians
        ``dx_next/dx`` (6, 6) and ``dx_next/dw`` (6, 2), what an EKF's prediction needs.
    measure : callable
        ``measure(x, sensors) -> z``, shape (len(sensors),).
    measurement_jacobian : callable
        ``measurement_jacobian(x, sensors) -> H``, shape (len(sensors), 6).
    """

    step: Callable[[Array, Array, Array, float], Array]
    transition: Callable[[Array, Array, Array, float], tuple[Array, Array, Array]]
    measure: Callable[[Array, Sequence[str]], Array]
    measurement_jacobian: Callable[[Array, Sequence[str]], Array]


def package_model(
    params: VehicleParams, method: model.Method, variant: model.Variant = "derived"
) -> PeerModel:
    """The package's public model functions: ``discrete_step``, ``step_jacobians``,
    ``measure`` and ``measurement_jacobian`` of :mod:`agv.model`."""

    def step(x: Array, u: Array, w: Array, h: float) -> Array:
        return model.discrete_step(x, u, w, h, params, method, variant)

    def transition(x: Array, u: Array, w: Array, h: float) -> tuple[Array, Array, Array]:
        return (step(x, u, w, h), *model.step_jacobians(x, u, w, h, params, method, variant))

    return PeerModel(step, transition, model.measure, model.measurement_jacobian)


# The equations of motion typed out by hand ----------------------------------------------


class HandDynamics:
    """The derived equations of motion, in plain numpy, for one state or a stack of them.

    ``M(psi) (phi_ddot, psi_ddot) + C = (tau_phi, tau_psi)`` with, ``k = rp / L``,

    * ``M = [[a rp^2 cos^2 psi + 2 b k^2 sin^2 psi + Ipy, -Ipz k sin psi],
      [-Ipz k sin psi, Ipz]]``,
    * ``C = ((2 b k^2 - a rp^2) phi_dot psi_dot sin psi cos psi,
      -Ipz k phi_dot psi_dot cos psi)``,

    and the kinematics ``x' = rp phi_dot cos theta cos psi``, ``y' = rp phi_dot sin theta
    cos psi``, ``theta' = -k phi_dot sin psi`` (the book's chapter 1; the report prints
    ``b`` where the derivation gives ``2 b``).

    Parameters
    ----------
    params : VehicleParams
        The vehicle; only ``rp``, ``L``, ``a``, ``b``, ``Ipy`` and ``Ipz`` enter.
    """

    def __init__(self, params: VehicleParams) -> None:
        self.rp, self.L = float(params.rp), float(params.L)
        self.a, self.b = float(params.a), float(params.b)
        self.Ipy, self.Ipz = float(params.Ipy), float(params.Ipz)

    def f(self, x: Array, u: Array) -> Array:
        """``x'`` at the states ``x`` (..., 6) under the torques ``u`` (..., 2)."""
        rp, L, a, b, Ipy, Ipz = self.rp, self.L, self.a, self.b, self.Ipy, self.Ipz
        theta, psi, psi_dot, phi_dot = x[..., 2], x[..., 3], x[..., 4], x[..., 5]
        s, c = np.sin(psi), np.cos(psi)
        k = rp / L
        m11 = a * rp**2 * c**2 + 2 * b * k**2 * s**2 + Ipy
        m12 = -Ipz * k * s
        m22 = Ipz
        r1 = u[..., 0] - (2 * b * k**2 - a * rp**2) * phi_dot * psi_dot * s * c
        r2 = u[..., 1] + Ipz * k * phi_dot * psi_dot * c
        det = m11 * m22 - m12 * m12
        phi_ddot = (m22 * r1 - m12 * r2) / det
        psi_ddot = (m11 * r2 - m12 * r1) / det
        speed = rp * phi_dot * c
        return np.stack(
            [
                speed * np.cos(theta),
                speed * np.sin(theta),
                -k * phi_dot * s,
                psi_dot,
                psi_ddot,
                phi_ddot,
            ],
            axis=-1,
        )

    def step(self, x: Array, u: Array, w: Array, h: float, method: str = "rk4") -> Array:
        """One Euler or classical Runge-Kutta step of ``h`` s with ``u + w`` held, for
        states (..., 6) and torques (..., 2)."""
        torque = u + w
        k1 = self.f(x, torque)
        if method == "euler":
            return x + h * k1
        k2 = self.f(x + 0.5 * h * k1, torque)
        k3 = self.f(x + 0.5 * h * k2, torque)
        k4 = self.f(x + h * k3, torque)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def forward_difference(function: Callable[[Array], Array], point: Array) -> tuple[Array, Array]:
    """``function(point)`` and ``d function / d point`` by forward differences, with steps
    ``sqrt(eps) max(1, |p_i|)``.

    ``function`` maps points (N, n) to values (N, m); it is called once, on the point and
    its ``n`` moved copies stacked.
    """
    steps = math.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(point))
    points = point + np.vstack([np.zeros(point.size), np.diag(steps)])
    values = function(points)
    return values[0], ((values[1:] - values[0]) / steps[:, None]).T


def hand_measure(x: Array, sensors: Sequence[str]) -> Array:
    """The four sensors, typed out: ``phi_dot``, ``psi``, ``x`` and the softened range."""
    outputs = {
        "phi_dot": x[5],
        "psi": x[3],
        "x": x[0],
        "d_a": np.sqrt(x[0] ** 2 + x[1] ** 2 + model.RANGE_SOFTENING**2),
    }
    return np.array([outputs[name] for name in sensors])


def hand_measurement_jacobian(x: Array, sensors: Sequence[str]) -> Array:
    """The rows of ``H`` of :func:`hand_measure`, typed out."""
    rows = np.zeros((len(sensors), STATE_SIZE))
    for i, name in enumerate(sensors):
        if name == "phi_dot":
            rows[i, 5] = 1.0
        elif name == "psi":
            rows[i, 3] = 1.0
        elif name == "x":
            rows[i, 0] = 1.0
        else:
            distance = np.sqrt(x[0] ** 2 + x[1] ** 2 + model.RANGE_SOFTENING**2)
            rows[i, 0], rows[i, 1] = x[0] / distance, x[1] / distance
    return rows


def hand_model(params: VehicleParams, method: str = "rk4") -> PeerModel:
    """The equations typed out (:class:`HandDynamics`), with forward-difference ``F``, ``D``.

    The nine steps the differences need, from the state and its eight moved copies, are
    one call on a stack, and the first of them is the predicted state.
    """
    dynamics = HandDynamics(params)

    def step(x: Array, u: Array, w: Array, h: float) -> Array:
        return dynamics.step(x, u, w, h, method)

    def transition(x: Array, u: Array, w: Array, h: float) -> tuple[Array, Array, Array]:
        x_next, joint = forward_difference(
            lambda z: dynamics.step(z[:, :STATE_SIZE], u, z[:, STATE_SIZE:], h, method),
            np.concatenate([x, w]),
        )
        return x_next, joint[:, :STATE_SIZE], joint[:, STATE_SIZE:]

    return PeerModel(step, transition, hand_measure, hand_measurement_jacobian)


def hand_model_error(params: VehicleParams, count: int = 200, seed: int = 0) -> float:
    """Largest relative difference of the hand-typed model from :mod:`agv.model`.

    Over ``count`` random states and torques, as one stack and state by state: ``f``
    against :func:`agv.model.continuous_dynamics`, the RK4 and Euler steps against
    :func:`agv.model.discrete_step`, ``h`` and ``H`` against :func:`agv.model.measure` and
    :func:`agv.model.measurement_jacobian`; each difference over ``max(1, |reference|)``.
    """
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1, 1, (count, STATE_SIZE)) * [8.0, 8.0, np.pi, 1.2, 1.0, 12.0]
    torques = rng.uniform(-12, 12, (count, 2))
    noises = rng.normal(0, [0.06, 0.001], (count, 2))
    dynamics = HandDynamics(params)
    sensors = model.SENSOR_NAMES

    def compare(ours: Array, reference: Array) -> float:
        return float(np.max(np.abs(ours - reference) / np.maximum(1.0, np.abs(reference))))

    worst = compare(
        dynamics.f(states, torques + noises),
        model.continuous_dynamics(states, torques + noises, params),
    )
    for method in ("rk4", "euler"):
        worst = max(
            worst,
            compare(
                dynamics.step(states, torques, noises, 0.05, method),
                model.discrete_step(states, torques, noises, 0.05, params, method),
            ),
        )
    for x, u, w in zip(states, torques, noises, strict=True):
        worst = max(
            worst,
            compare(
                dynamics.step(x, u, w, 0.05), model.discrete_step(x, u, w, 0.05, params, "rk4")
            ),
            compare(hand_measure(x, sensors), model.measure(x, sensors)),
            compare(hand_measurement_jacobian(x, sensors), model.measurement_jacobian(x, sensors)),
        )
    return worst


# The filters -----------------------------------------------------------------------------


def _wrap_rows(rows: tuple[int, ...]) -> Callable[[Array, Array], Array]:
    """``a - b`` with the given entries wrapped: filterpy's ``residual`` argument."""

    def residual(a: Array, b: Array) -> Array:
        difference = np.subtract(a, b)
        if rows:
            difference[list(rows)] = wrap(difference[list(rows)])
        return difference

    return residual


def _angle_rows(sensors: Sequence[str]) -> tuple[int, ...]:
    return tuple(i for i, name in enumerate(sensors) if name in ANGLE_SENSORS)


class _ModelEKF(ExtendedKalmanFilter):
    """filterpy's EKF whose mean prediction runs the model (filterpy's own is ``F x``).

    filterpy's documentation asks for this: override ``predict_x`` with the nonlinear
    propagation; ``predict()`` then adds ``F P F^T + Q`` with the ``F`` and ``Q`` set by
    the caller. The caller also sets :attr:`predicted`, the mean that the model gave with
    ``F`` (so that the model runs once per piece).
    """

    def __init__(self, augmented: bool) -> None:
        size = STATE_SIZE + NOISE_SIZE if augmented else STATE_SIZE
        super().__init__(dim_x=size, dim_z=1)
        self.augmented = augmented
        self.predicted = np.zeros(size)

    def predict_x(self, u: object = 0) -> None:
        self.x = self.predicted


def _transition(x: Array, step: Step, Q: Array, peer: PeerModel) -> tuple[Array, Array, Array]:
    """Predicted mean, ``F`` and ``Q`` of filterpy's prediction into ``step`` from ``x``.

    Over the pieces, ``F = F_2 F_1``, ``D = F_2 D_1 + D_2``. Six states: ``(F, D Q D^T)``;
    eight, augmented with the step's noise: ``[[F, D], [0, I]]`` inside a grid step and
    ``[[F, D], [0, 0]]`` with ``blockdiag(0, Q)`` at its start.
    """
    augmented = x.size > STATE_SIZE
    state = x[:STATE_SIZE]
    w = x[STATE_SIZE:] if augmented else np.zeros(NOISE_SIZE)
    F, D = np.eye(STATE_SIZE), np.zeros((STATE_SIZE, NOISE_SIZE))
    for duration, nominal in step.pieces:
        state, F_piece, D_piece = peer.transition(state, nominal, w, duration)
        F, D = F_piece @ F, F_piece @ D + D_piece
    if not augmented:
        if not step.fresh_noise:
            raise ValueError("a six-state EKF needs fresh input noise at every step")
        return state, F, D @ Q @ D.T
    size = STATE_SIZE + NOISE_SIZE
    A = np.zeros((size, size))
    A[:STATE_SIZE, :STATE_SIZE] = F
    A[:STATE_SIZE, STATE_SIZE:] = D
    process = np.zeros((size, size))
    if step.fresh_noise:
        process[STATE_SIZE:, STATE_SIZE:] = Q
        mean = np.concatenate([state, np.zeros(NOISE_SIZE)])
    else:
        A[STATE_SIZE:, STATE_SIZE:] = np.eye(NOISE_SIZE)
        mean = np.concatenate([state, w])
    return mean, A, process


def filterpy_ekf(
    steps: Sequence[Step],
    x0: Array,
    P0: Array,
    Q: Array,
    peer: PeerModel,
    *,
    augmented: bool,
    transitions: bool = False,
) -> tuple[Array, ...]:
    """filterpy's ``ExtendedKalmanFilter`` over ``steps``.

    Parameters
    ----------
    steps : sequence of Step
    x0 : numpy.ndarray, shape (6,)
        Initial mean.
    P0 : numpy.ndarray, shape (6, 6)
        Initial covariance.
    Q : numpy.ndarray, shape (2, 2)
        Covariance of the input noise held over each grid step.
    peer : PeerModel
        The model filterpy is given.
    augmented : bool
        Carry the step's input noise in the state (eight states, as the package does), or
        filter the six states with ``Q_k = D Q D^T`` (only where every step starts fresh).
    transitions : bool
        Also return each step's transition Jacobian and process noise, what filterpy's
        ``rts_smoother`` takes.

    Returns
    -------
    means : numpy.ndarray, shape (len(steps), n)
        After each step's update (``n`` = 6 or 8).
    covariances : numpy.ndarray, shape (len(steps), n, n)
    jacobians, noises : numpy.ndarray, shape (len(steps), n, n)
        Only with ``transitions``: the prediction into each step (identity and zero for
        the first).
    """
    kf = _ModelEKF(augmented)
    kf.x = np.zeros(kf.dim_x)
    kf.x[:STATE_SIZE] = x0
    kf.P = np.zeros((kf.dim_x, kf.dim_x))
    kf.P[:STATE_SIZE, :STATE_SIZE] = P0
    if augmented:
        kf.P[STATE_SIZE:, STATE_SIZE:] = Q

    def measure(x: Array, sensors: tuple[str, ...]) -> Array:
        return peer.measure(x[:STATE_SIZE], sensors)

    def jacobian(x: Array, sensors: tuple[str, ...]) -> Array:
        rows = peer.measurement_jacobian(x[:STATE_SIZE], sensors)
        if not augmented:
            return rows
        return np.hstack([rows, np.zeros((len(sensors), NOISE_SIZE))])

    means = np.empty((len(steps), kf.dim_x))
    covariances = np.empty((len(steps), kf.dim_x, kf.dim_x))
    jacobians = np.broadcast_to(np.eye(kf.dim_x), covariances.shape).copy()
    noises = np.zeros_like(covariances)
    for j, step in enumerate(steps):
        if step.pieces:
            kf.predicted, kf.F, kf.Q = _transition(kf.x, step, Q, peer)
            kf.predict()
            jacobians[j], noises[j] = kf.F, kf.Q
        if step.sensors:
            kf.R = np.diag(step.variances)
            kf.update(
                step.values,
                jacobian,
                measure,
                args=(step.sensors,),
                hx_args=(step.sensors,),
                residual=_wrap_rows(_angle_rows(step.sensors)),
            )
        means[j] = kf.x
        covariances[j] = kf.P
    if transitions:
        return means, covariances, jacobians, noises
    return means, covariances


def centred_mean(columns: tuple[int, ...]) -> Callable[[Array, Array], Array]:
    """A ``mean_fn`` for filterpy's unscented transform that averages angles safely.

    The weighted mean of every column, except that the angle ``columns`` are averaged as
    offsets from the central sigma point, each offset wrapped: the mean angle is
    ``a_0 + sum_i W_i wrap(a_i - a_0)``, which stays right when the points straddle
    ``+-pi`` and whatever the sign of the weights.
    """

    def mean(sigmas: Array, weights: Array) -> Array:
        result = weights @ sigmas
        for column in columns:
            centre = sigmas[0, column]
            result[column] = centre + weights @ wrap(sigmas[:, column] - centre)
        return result

    return mean


def filterpy_ukf(
    steps: Sequence[Step],
    x0: Array,
    P0: Array,
    Q: Array,
    peer: PeerModel,
    *,
    alpha: float = 1.0,
    beta: float = 2.0,
    kappa: float = 0.0,
) -> tuple[Array, Array]:
    """filterpy's ``UnscentedKalmanFilter`` over ``steps``, with the augmented state.

    The state is ``(x, w)``, eight entries, as in the package and the report; the sigma
    points are ``MerweScaledSigmaPoints(8, alpha, beta, kappa)``, each propagated by one
    call of ``peer.step`` per piece (filterpy calls ``fx`` point by point). filterpy draws
    fresh sigma points from the predicted moments before each update; the first step,
    which has no prediction, is given them by hand. Angles: state differences of theta
    and psi and innovations of psi are wrapped, means of angles are
    :func:`centred_mean`.

    Returns
    -------
    means : numpy.ndarray, shape (len(steps), 8)
    covariances : numpy.ndarray, shape (len(steps), 8, 8)
    """
    size = STATE_SIZE + NOISE_SIZE
    points = MerweScaledSigmaPoints(size, alpha, beta, kappa)

    def fx(sigma: Array, _dt: float, step: Step) -> Array:
        x, w = sigma[:STATE_SIZE], sigma[STATE_SIZE:]
        for duration, nominal in step.pieces:
            x = peer.step(x, nominal, w, duration)
        return np.concatenate([x, np.zeros(NOISE_SIZE) if step.fresh_noise else w])

    def hx(sigma: Array, sensors: tuple[str, ...]) -> Array:
        return peer.measure(sigma[:STATE_SIZE], sensors)

    kf = UnscentedKalmanFilter(
        dim_x=size,
        dim_z=1,
        dt=0.0,
        hx=hx,
        fx=fx,
        points=points,
        x_mean_fn=centred_mean(ANGLE_STATES),
        residual_x=_wrap_rows(ANGLE_STATES),
    )
    kf.x = np.zeros(size)
    kf.x[:STATE_SIZE] = x0
    kf.P = np.zeros((size, size))
    kf.P[:STATE_SIZE, :STATE_SIZE] = P0
    kf.P[STATE_SIZE:, STATE_SIZE:] = Q
    fresh = np.zeros((size, size))
    fresh[STATE_SIZE:, STATE_SIZE:] = Q
    means = np.empty((len(steps), size))
    covariances = np.empty((len(steps), size, size))
    for j, step in enumerate(steps):
        if step.pieces:
            kf.Q = fresh if step.fresh_noise else np.zeros((size, size))
            kf.predict(step=step)
        else:
            kf.sigmas_f = points.sigma_points(kf.x, kf.P)
        if step.sensors:
            rows = _angle_rows(step.sensors)
            kf.residual_z = _wrap_rows(rows)
            kf.z_mean = centred_mean(rows)
            kf.update(step.values, R=np.diag(step.variances), sensors=step.sensors)
        means[j] = kf.x
        covariances[j] = kf.P
    return means, covariances
