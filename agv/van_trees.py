"""A Bayesian Cramer-Rao bound that is a theorem for this model: the Van Trees bound.

What is random in a run is ``theta = (x_0, w_0, ..., w_(K-1))``: the initial state and
the input noise of every grid step, held over its step. Their prior is Gaussian with the
invertible information ``Lambda = blockdiag(P0^-1, Q^-1, ..., Q^-1)``, although the noise
that reaches the state, ``D Q D^T``, is singular. Every state is a function of them,
``x(t) = g_t(theta)`` (the flow, each step's noise held over the step, the profile's edges
inside steps), and every sample is ``z_i = h_i(g_(t_i)(theta)) + v_i`` with
``v_i ~ N(0, r_i)``.

The theorem
-----------
Van Trees' inequality (Van Trees 1968; Gill and Levit 1995; for a function of the
parameter, Van Trees and Bell 2007, introduction): for every estimator ``x^_k`` of
``x_k = g_k(theta)`` that is a function of the samples up to ``t_k``,

    E[(x^_k - x_k)(x^_k - x_k)^T]  >=  C_k J_k^-1 C_k^T,
    C_k = E[d g_k / d theta],   J_k = Lambda + E[sum_(t_i <= t_k) G_i^T r_i^-1 G_i],

with ``G_i = d h_i(g_(t_i)(theta)) / d theta`` and the expectations over ``theta`` drawn
from its prior (the truths of ``simulate_many(..., start="prior")``). The proof is the
covariance inequality between the error and the score ``psi = d log p(z, theta)/d theta``:
``E[psi psi^T] = J_k`` for Gaussian samples of mean ``h_i(g(theta))``, and
``E[(x^_k - x_k) psi^T] = C_k`` by integration by parts over ``theta``. Its conditions:
the joint density ``p(z, theta)`` is differentiable in ``theta`` (the Gaussian prior
and noise; the flow of smooth equations of motion, whose mass matrix is invertible
everywhere; the measurement functions, the lidar's range softened by
:data:`agv.model.RANGE_SOFTENING` so that it is smooth at the origin); ``J_k`` is finite
and invertible (``Lambda`` alone is); and the boundary terms of the integration by parts
vanish, ``p(theta) (x^_k - g_k(theta)) -> 0`` as ``|theta| -> infinity`` (the Gaussian
prior decays faster than the flow can grow). No condition asks for an unbiased estimator
or for invertible process noise.

Only ``x_0`` and the noise of the steps before ``t_k`` enter ``x_k`` and the samples up to
``t_k``; the later steps' noise is independent of both, and its block of ``J`` separates
exactly. So ``theta_k = (x_0, w_0, ..., w_(k-1))``, of size ``6 + 2 k``.

How it is computed
------------------
Along each truth the sensitivity ``S(t) = d x(t) / d theta`` is carried event by event on
the filters' timeline (:mod:`agv.filters.timeline`): ``S <- F S`` and ``S[:, w_k] += D``
over each piece, with ``F`` and ``D`` the Jacobians of the filters' flow (one Runge-Kutta
step per piece) at the true state, which is set back onto the truth at every grid time.
Each sample adds its rows ``r^-1/2 H S`` to the information. The expectations are sample
means over the ``R`` truths; ``C J^-1 C^T`` is then computed by a Cholesky factorisation
at every grid time.

The Monte Carlo error of the estimate
-------------------------------------
The bound is a nonlinear function of two sample means. It is jointly convex in them
(the matrix-fractional function), so by Jensen's inequality its estimate is biased
*upward*, by O(1/R), on top of a random error of O(R^-1/2). The truths are split into
``groups`` of equal size, and the bound computed from each group as well: the standard
error of the full estimate is the groups' standard deviation over ``sqrt(groups)``, and its
bias, which scales as 1/R, is the groups' mean minus the full estimate, over
``groups - 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import blas, cho_factor, cho_solve

from agv._checks import count, real
from agv.bound import GridCovariance, Truths, _with_sensors
from agv.filters.augmented import linearised_flow
from agv.filters.gaussian import symmetrize
from agv.filters.system import AgvSystem, System
from agv.filters.timeline import build_timeline
from agv.model import Method
from agv.scenario import TIME_TOLERANCE, Sensor


@dataclass(frozen=True, eq=False)
class VanTreesBound(GridCovariance):
    """The Van Trees bound on the scenario's grid, with its Monte Carlo error: no
    estimator's RMSE is below :attr:`std`.

    Attributes
    ----------
    t : numpy.ndarray, shape (K + 1,)
        The grid, s.
    cov : numpy.ndarray, shape (K + 1, n, n)
        The bound ``C_k J_k^-1 C_k^T``, its expectations estimated over every truth.
    group_cov : numpy.ndarray, shape (G, K + 1, n, n)
        The same from each of ``G`` disjoint groups of the truths, at every
        ``error_every``-th grid time (NaN at the others).
    runs : int
        The number of truths.
    """

    group_cov: NDArray[np.float64]
    runs: int

    @property
    def standard_error(self) -> NDArray[np.float64]:
        """Monte Carlo standard error of :attr:`cov`, entry by entry, (K + 1, n, n)."""
        groups = self.group_cov.shape[0]
        if groups < 2:
            raise ValueError("the standard error needs at least 2 groups of truths")
        return self.group_cov.std(axis=0, ddof=1) / np.sqrt(groups)

    @property
    def bias(self) -> NDArray[np.float64]:
        """Estimated bias of :attr:`cov` from the finite number of truths (positive on the
        diagonal: the estimate is too high by about this much), (K + 1, n, n)."""
        groups = self.group_cov.shape[0]
        if groups < 2:
            raise ValueError("the bias needs at least 2 groups of truths")
        return (self.group_cov.mean(axis=0) - self.cov) / (groups - 1)


def van_trees_bound(
    truths: Truths,
    *,
    P0: NDArray[np.float64] | None = None,
    method: Method = "rk4",
    sensors: Sequence[Sensor] | None = None,
    system: System | None = None,
    groups: int = 5,
    error_every: int = 5,
    until: float | None = None,
) -> VanTreesBound:
    """The Van Trees bound of every grid time, its expectations over ``truths``.

    Parameters
    ----------
    truths : Run or Batch
        Truths drawn from the prior (``simulate_many(..., start="prior")``): their
        states on the grid (``x``), the noise each step held (``input_noise``) and their
        samples (``measurements``, whose times and sensors set the timeline; a NaN
        sample is missing and brings no information in that run).
    P0 : array_like, shape (n, n), optional
        The prior covariance of the initial state; the scenario's by default.
    method : {"rk4", "euler"}
        How the Jacobians of each piece are computed.
    sensors : sequence of Sensor, optional
        Sensors of the scenario's names and periods with other variances: the bound of the
        same truths with better (or worse) sensors.
    system : System, optional
        Another model (a :class:`agv.filters.system.LinearSystem`, a scalar model).
    groups : int
        Into how many disjoint groups the truths are split for the Monte Carlo error
        (see the module's docstring); at most the number of truths.
    error_every : int
        The groups' bounds are computed at every ``error_every``-th grid time (they cost
        a factorisation each), NaN at the others.
    until : float, optional
        The bound of the grid times up to this one only, s (the cost grows with the
        square of the number of steps: the parameter grows by a noise block each step);
        the whole grid by default.

    Returns
    -------
    VanTreesBound

    Raises
    ------
    TypeError, ValueError
        For ``groups`` that is not a whole number from 1 to the number of truths, an
        ``until`` that is not a real number from 0 on, or ``sensors`` of other names or
        periods than the scenario's.
    """
    scenario = truths.scenario
    if sensors is not None:
        scenario = _with_sensors(scenario, sensors)
    system = AgvSystem(scenario.params, method) if system is None else system
    n, m = system.state_size, system.noise_size
    truth = np.asarray(truths.x, dtype=float).reshape(-1, *np.shape(truths.x)[-2:])
    runs = truth.shape[0]
    groups = count(groups, "groups")
    error_every = count(error_every, "error_every")
    if groups > runs:
        raise ValueError(f"groups must be at most the number of truths, {runs}; got {groups}")
    noise = np.asarray(truths.input_noise, dtype=float).reshape(runs, -1, m)
    measurements = truths.measurements
    present = ~np.isnan(np.asarray(measurements.values).reshape(runs, -1))
    timeline = build_timeline(scenario, measurements, "exact")
    grid = scenario.grid
    if until is not None:
        until = real(until, "until")
        if until < 0:
            raise ValueError(f"until must be a time from 0 on, s; got {until}")
        grid = grid[grid <= until + TIME_TOLERANCE]
    P0 = scenario.P0 if P0 is None else np.asarray(P0, dtype=float)
    size = n + m * (grid.size - 1)
    prior = _prior_information(P0, scenario.input_noise_cov, grid.size - 1)
    member = np.arange(runs) % groups
    sizes = np.bincount(member, minlength=groups)
    sensitivity = np.zeros((runs, n, size))
    sensitivity[:, :, :n] = np.eye(n)
    information = np.zeros((groups, size, size))  # upper triangles, summed over truths
    cov = np.empty((grid.size, n, n))
    group_cov = np.full((groups, grid.size, n, n), np.nan)
    state = truth[:, 0]
    step = 0
    for j, event in enumerate(timeline.events[: timeline.grid_events[grid.size - 1] + 1]):
        width = n + m * (step + 1)
        if j:
            state, F, D = linearised_flow(system, state, noise[:, step], event.pieces)
            sensitivity[:, :, :width] = F @ sensitivity[:, :, :width]
            sensitivity[:, :, width - m : width] += D
        if event.fresh_noise:
            step = int(np.searchsorted(grid, event.time))
            state = truth[:, step]  # back onto the exact truth at every grid time
            width = n + m * step
        if event.records.size:
            rows = system.measurement_jacobian(state, event.sensors)
            rows = rows * (present[:, event.records] / np.sqrt(event.variances))[:, :, None]
            weighted = rows @ sensitivity[:, :, :width]
            for g in range(groups):
                flat = weighted[member == g].reshape(-1, width)
                information[g, :width, :width] += blas.dsyrk(1.0, flat.T)
        if event.fresh_noise:
            gradients = [sensitivity[member == g, :, :width].sum(axis=0) for g in range(groups)]
            for g in range(groups if step % error_every == 0 else 0):
                group_cov[g, step] = _bound(
                    prior[:width, :width], information[g, :width, :width] / sizes[g],
                    gradients[g] / sizes[g],
                )  # fmt: skip
            total = information[:, :width, :width].sum(axis=0) / runs
            cov[step] = _bound(prior[:width, :width], total, sum(gradients) / runs)
    return VanTreesBound(t=grid, cov=cov, group_cov=group_cov, runs=runs)


def _prior_information(P0: NDArray, Q: NDArray, steps: int) -> NDArray:
    """``blockdiag(P0^-1, Q^-1, ..., Q^-1)`` with ``steps`` noise blocks."""
    n, m = P0.shape[0], Q.shape[0]
    prior = np.zeros((n + m * steps, n + m * steps))
    prior[:n, :n] = np.linalg.inv(P0)
    inverse = np.linalg.inv(Q)
    for k in range(steps):
        prior[n + m * k : n + m * (k + 1), n + m * k : n + m * (k + 1)] = inverse
    return prior


def _bound(prior: NDArray, information: NDArray, gradient: NDArray) -> NDArray:
    """``C (Lambda + I)^-1 C^T`` from the upper triangle of ``I``."""
    factor = cho_factor(prior + information, lower=False, check_finite=False)
    return symmetrize(gradient @ cho_solve(factor, gradient.T, check_finite=False))
