"""A scalar nonlinear model and its exact posterior by quadrature, for the tests.

The state is one number that the first torque noise moves as a random walk,
``x(t + h) = x(t) + h w`` with ``w`` held over each grid step (the second noise reaches
nothing), sampled at every grid time through a smooth ramp,
``z = softplus(a x) / a + v``. With ``a = 20``, ``sigma_v = 0.05`` and unit variances it
is the two-step counter-example of the Van Trees module: from ``z_0`` alone, estimate
``x_1 = x_0 + w_0``.

The minimum mean squared error, the Van Trees bound and the old construction are computed
by quadrature, independently of the package; their errors are far below any Monte Carlo
error the tests compare them with.
"""

from dataclasses import dataclass

import numpy as np
from scipy import special, stats
from scipy.integrate import quad

from agv.measurements import Measurements
from agv.scenario import InputProfile, Scenario, Sensor

SHARPNESS = 20.0
SIGMA_V = 0.05
STEP = 0.05


@dataclass(frozen=True)
class RampSystem:
    """``x' = u_0`` (the second torque reaches nothing), observed through
    ``softplus(a x) / a`` by the sensor "x"."""

    sharpness: float = SHARPNESS

    state_size = 1
    noise_size = 2
    angle_states = ()
    angle_sensors = frozenset()

    def _check(self, sensors):
        if set(sensors) - {"x"}:
            raise ValueError(f"the ramp system has only the sensor 'x', got {sensors}")

    def flow(self, x, u, h):
        return x + h * u[:, :1]

    def flow_jacobians(self, x, u, h):
        count = x.shape[0]
        F = np.ones((count, 1, 1))
        D = np.zeros((count, 1, 2))
        D[:, 0, 0] = h
        return self.flow(x, u, h), F, D

    def measure(self, x, sensors):
        self._check(sensors)
        a = self.sharpness
        return np.repeat(np.logaddexp(0.0, a * x) / a, len(sensors), axis=1)

    def measurement_jacobian(self, x, sensors):
        self._check(sensors)
        return np.repeat(special.expit(self.sharpness * x)[:, None, :], len(sensors), axis=1)

    def measure_and_jacobian(self, x, sensors):
        return self.measure(x, sensors), self.measurement_jacobian(x, sensors)


def ramp_scenario(steps=1, q=1.0, p0=1.0):
    """The scenario of the ramp model: ``steps`` grid steps, each adding ``N(0, q)`` to
    the state, samples of variance ``SIGMA_V**2`` at every grid time. The scenario's own
    ``x0`` and ``P0`` are placeholders of the AGV's size: pass ``x0`` of shape (1,) and
    ``P0 = [[p0]]`` to the filters and bounds."""
    scenario = Scenario(
        name="ramp",
        description="a scalar random walk seen through a softplus ramp",
        duration=steps * STEP,
        inputs=InputProfile.pulses(0.0, ()),
        input_noise_cov=np.diag([q / STEP**2, 1.0]),
        sensors=(Sensor("x", STEP, SIGMA_V**2),),
        x0=np.zeros(6),
        P0=np.eye(6),
    )
    return scenario, np.array([[p0]])


def ramp_truths(scenario, p0, runs, seed, observed=None):
    """``runs`` truths from the prior ``N(0, p0)`` with their samples; ``observed`` (a
    boolean mask over the grid times) leaves the others' samples missing."""
    rng = np.random.default_rng(seed)
    steps = scenario.n_steps
    noise = rng.multivariate_normal(np.zeros(2), scenario.input_noise_cov, size=(runs, steps))
    x = np.empty((runs, steps + 1, 1))
    x[:, 0, 0] = np.sqrt(p0) * rng.standard_normal(runs)
    for k in range(steps):
        x[:, k + 1, 0] = x[:, k, 0] + STEP * noise[:, k, 0]
    values = RampSystem().measure(x.reshape(-1, 1), ("x",)).reshape(runs, steps + 1)
    values = values + SIGMA_V * rng.standard_normal(values.shape)
    if observed is not None:
        values[:, ~np.asarray(observed)] = np.nan
    measurements = Measurements(scenario.grid, np.full(steps + 1, "x"), values)
    return x, noise, measurements


def _expectation(function, p0=1.0):
    """``E[function(x)]`` for ``x ~ N(0, p0)`` by adaptive quadrature, split at the ramp."""

    def integrand(x):
        return function(x) * stats.norm.pdf(x, scale=np.sqrt(p0))

    return quad(integrand, -np.inf, 0.0)[0] + quad(integrand, 0.0, np.inf)[0]


def expected_sigmoid_squared(p0):
    """``E[sigmoid(a x)^2]`` for ``x ~ N(0, p0)``: the Fisher information of one sample,
    times ``SIGMA_V**2``."""
    return _expectation(lambda x: special.expit(SHARPNESS * x) ** 2, p0)


def linearised_at_truth_first_step(q=1.0, p0=1.0):
    """The counter-example's old construction: the covariance of ``x_1`` of an EKF
    linearised at the truth, ``(1/p0 + sigmoid(a x0)^2 / sigma_v^2)^-1 + q``, averaged
    over the truths as information."""

    def information(x):
        slope = special.expit(SHARPNESS * x) ** 2 / SIGMA_V**2
        return 1.0 / (1.0 / (1.0 / p0 + slope) + q)

    return 1.0 / _expectation(information, p0)


def bayes_risk_first_step(q=1.0, p0=1.0, points=4001, samples=1001):
    """The minimum mean squared error of ``x_1`` given ``z_0``,
    ``q + E[Var(x_0 | z_0)]``, by quadrature on grids of ``x_0`` and ``z_0``."""
    x = np.linspace(-8.0 * np.sqrt(p0), 8.0 * np.sqrt(p0), points)
    prior = stats.norm.pdf(x, scale=np.sqrt(p0)) * (x[1] - x[0])
    ramp = np.logaddexp(0.0, SHARPNESS * x) / SHARPNESS
    z = np.linspace(-7 * SIGMA_V, ramp[-1] + 7 * SIGMA_V, samples)
    risk = 0.0
    for chunk in np.array_split(z, 50):
        joint = stats.norm.pdf(chunk[:, None], loc=ramp, scale=SIGMA_V) * prior
        evidence = joint.sum(axis=1)
        mean = joint @ x / evidence
        risk += np.sum(joint @ x**2 - evidence * mean**2) * (z[1] - z[0])
    return q + risk
