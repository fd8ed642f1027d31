"""The extended Kalman filter, with an optional iterated (Gauss-Newton) update.

:func:`ekf` checks its arguments once (:func:`agv.filters.problem.prepare`) and runs the
loop :func:`run` over the events of the timeline: at each event the prediction from the
previous one (:func:`predict`), then the update with the samples present (:func:`update`).

The filter works on the augmented state ``x^a = (x, w)`` (:mod:`agv.filters.augmented`):
inside a grid step the noise ``w`` stays (it is the same until the step ends), and at a
grid time it is replaced by the next step's fresh noise. So the noise's effect over a whole
step is ``D Q D^T``, and a sample inside the step also tells the filter about that step's
``w``. The update is the Kalman update of the samples present at the event, stacked, in
Joseph form (:func:`agv.filters.gaussian.correct`).

With ``iterations > 1`` the update is iterated (Bell and Cathey 1993): the measurement
function is relinearised about the updated mean, ``x_(i+1) = x^- + K_i (z - h(x_i) -
H_i (x^- - x_i))``, which is the Gauss-Newton method for the maximum a posteriori state.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv.filters import record
from agv.filters.augmented import augmented_transition, linearised_flow
from agv.filters.gate import Gate
from agv.filters.gaussian import Correction, correct, symmetrize, wrap_columns
from agv.filters.options import EkfOptions, Store
from agv.filters.presets import COMPONENTS, GATE
from agv.filters.problem import Problem, prepare
from agv.filters.record import Prediction
from agv.filters.result import FilterResult
from agv.filters.system import FilterScenario, System
from agv.filters.timeline import Event, Timing
from agv.measurements import Measurements
from agv.model import Method, Variant


def ekf(
    measurements: Measurements,
    scenario: FilterScenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None = None,
    method: Method = "rk4",
    timing: Timing = "exact",
    variant: Variant = "derived",
    slips: Collection[str] = (),
    gate: float | None = GATE,
    components: int = COMPONENTS,
    store: Store = "all",
    iterations: int = 1,
    system: System | None = None,
    lateral_components: int = 1,
    reopen: int | None = None,
    clutter: Mapping[str, float] | None = None,
    merge: float | None = None,
    prune: float | None = None,
) -> FilterResult:
    """Extended Kalman filter of one run or of a batch of runs.

    Parameters
    ----------
    measurements : Measurements
        The samples; a batch (values of shape (runs, n)) is filtered run by run, all at
        once. A NaN sample is missing and skipped, in exactly the runs where it is NaN.
    scenario : Scenario
        The nominal inputs, the input-noise covariance ``Q``, the sensors' variances, the
        grid and ``P0`` (any :class:`agv.filters.system.FilterScenario`).
    x0 : array_like, shape (6,) or (runs, 6)
        Initial mean: a run's ``x0_estimate`` (starting at the truth would hide the
        transient). One mean serves every run of a batch.
    P0 : array_like, shape (6, 6), optional
        Initial covariance, symmetric positive definite; the scenario's by default.
    method : {"rk4", "euler"}
        Discretisation of each prediction interval (the report: Euler).
    timing : {"exact", "tick"}
        Samples at their own times with the input profile's exact edges, or the report's
        scheme on the 0.05 s grid (see :mod:`agv.filters.timeline`).
    variant : {"derived", "report"}
        The filter's equations of motion.
    slips : collection of str
        The report's EKF-listing slips to reproduce, from
        :data:`agv.filters.system.SLIPS`; none by default.
    gate : float or None
        Probability of the chi-square gate on each sample's innovation: a sample outside
        ``chi2.ppf(gate, 1)`` of its innovation variance is rejected (and reported in the
        result); ``None`` uses every sample. On by default (:data:`~agv.filters.presets.GATE`).
    components : int
        Gaussian-sum components of the prior, split along the heading
        (:mod:`agv.filters.mixture`); 1 is a single Gaussian. The default,
        :data:`~agv.filters.presets.COMPONENTS`, is the Monte Carlo chapter's recommended
        configuration; ``**agv.filters.PLAIN`` gives the plain, ungated filter and
        ``**agv.filters.REPORT`` the report's configuration, ``**agv.filters.ROBUST`` the
        configuration that cannot lock itself out (:data:`~agv.filters.presets.ROBUST`).
    store : {"all", "smoother", "grid"}
        Keep every event's moments (``"smoother"``: the same, what a smoother needs); or
        only the moments at the grid times and the innovations (a Monte Carlo evaluation,
        in a fraction of the memory).
    iterations : int
        Gauss-Newton iterations of each update; 1 is the plain EKF.
    system : System, optional
        A model of one's own (for example :class:`agv.filters.system.LinearSystem`)
        instead of the AGV; ``method``, ``variant`` and ``slips`` must then keep their
        defaults.
    lateral_components : int
        Components along ``y`` of each heading component
        (:func:`agv.filters.mixture.split_prior`); 1: the split is along the heading alone.
    reopen : int or None
        After this many consecutive samples of a sensor outside the gate, use the next ones
        until one falls inside (:class:`agv.filters.gate.ReopeningGate`); None: never.
    clutter : mapping of str to float, optional
        Each sensor's clutter density (per unit of its reading): a Gaussian sum's
        components are then gated each on its own, and a rejected sample weighs a
        component by this density (:func:`agv.filters.mixture.clutter_log_likelihood`).
        None: the mixture is gated as a whole.
    merge, prune : float or None
        After every grid step, merge a Gaussian sum's components closer than ``merge``
        (symmetric Kullback-Leibler divergence) and drop those lighter than ``prune``
        (:mod:`agv.filters.reduction`). A sum so reduced keeps no components' run
        (``result.components`` is None), so it cannot be smoothed.

    Returns
    -------
    FilterResult

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type, shape or value; the message names the argument.
    """
    options = EkfOptions(
        method=method, timing=timing, variant=variant, slips=slips, gate=gate,
        components=components, store=store, lateral_components=lateral_components,
        reopen=reopen, clutter=clutter, merge=merge, prune=prune, iterations=iterations,
    )  # fmt: skip
    problem = prepare(measurements, scenario, x0, P0=P0, system=system, options=options)
    return run(problem, options)


def run(problem: Problem, options: EkfOptions) -> FilterResult:
    """The EKF over the events of a prepared problem: predict into each event, then update
    with its samples. ``problem`` may be reused for other options of the same data."""
    system, events = problem.system, problem.timeline.events
    mean, cov = problem.prior()
    recorder = record.start(problem, options, mean, cov)
    for j, event in enumerate(events):
        if j:
            prediction = predict(system, mean, cov, event, problem.Q)
            mean, cov = prediction.mean, prediction.cov
            recorder.predicted(j, prediction)
        if event.records.size:
            samples = recorder.values[:, event.records]
            correction = update(
                system, mean, cov, event, samples, recorder.gate, options.iterations
            )
            mean, cov = correction.mean, correction.cov
            recorder.updated(j, event, correction)
        mean, cov = recorder.filtered(j, mean, cov)
    return recorder.result("ekf" if options.iterations == 1 else "iekf", options)


def predict(system: System, mean: NDArray, cov: NDArray, event: Event, Q: NDArray) -> Prediction:
    """The prediction into ``event``, linearised about the previous mean, of every run.

    With ``x^a = (x, w)`` and the Jacobians ``F``, ``D`` of the step composed over the
    event's pieces (:func:`agv.filters.augmented.linearised_flow`),

        x_j|j-1 = f_d(x_j-1|j-1, u + w_j-1|j-1),
        w_j|j-1 = w_j-1|j-1 inside a grid step, 0 at a grid time,
        P^a_j|j-1 = A P^a_j-1|j-1 A^T (+ blockdiag(0, Q) at a grid time),

    with ``A = [[F, D], [0, I]]`` inside a step and ``[[F, D], [0, 0]]`` at a grid time.

    Parameters
    ----------
    system : System
    mean : numpy.ndarray, shape (R, n_a)
    cov : numpy.ndarray, shape (R, n_a, n_a)
    event : Event
        Its pieces and whether it is a grid time.
    Q : numpy.ndarray, shape (m, m)

    Returns
    -------
    Prediction
        With ``cross_cov = P^a_j-1|j-1 A^T``, what the RTS smoother needs.
    """
    n = system.state_size
    x, w = mean[:, :n], mean[:, n:]
    x, F, D = linearised_flow(system, x, w, event.pieces)
    A = augmented_transition(F, D, event.fresh_noise)
    predicted = np.empty_like(mean)
    predicted[:, :n] = x
    predicted[:, n:] = 0.0 if event.fresh_noise else w
    cross = cov @ np.swapaxes(A, 1, 2)
    predicted_cov = A @ cross
    if event.fresh_noise:
        predicted_cov[:, n:, n:] = Q
    return Prediction(predicted, symmetrize(predicted_cov), cross)


def update(
    system: System,
    mean: NDArray,
    cov: NDArray,
    event: Event,
    values: NDArray,
    gate: Gate,
    iterations: int = 1,
) -> Correction:
    """The update at ``event`` with its samples ``values`` (R, k), linearised about the
    predicted mean, of every run.

    With the samples' stacked ``h`` and ``H`` (zero in the noise's columns),

        z~ = z - h(x^-)   (angle rows wrapped),   S = H P^- H^T + R,
        K = P^- H^T S^-1,   x^+ = x^- + K z~,
        P^+ = (I - K H) P^- (I - K H)^T + K R K^T   (Joseph form),

    over the samples the gate lets through (:mod:`agv.filters.gate`). With
    ``iterations > 1`` the update is relinearised about its own result ``x_i`` with the
    residual ``z - h(x_i) - H_i (x^- - x_i)``; the innovations reported are the first ones.

    Returns
    -------
    Correction
    """
    n = system.state_size
    sensors = event.sensors
    angle_rows = tuple(i for i, name in enumerate(sensors) if name in system.angle_sensors)
    noise = np.diag(event.variances)
    prior = mean[:, :n]
    point = prior
    first = used = rejected = None
    for iteration in range(iterations):
        outputs, rows = system.measure_and_jacobian(point, sensors)
        H = np.zeros((mean.shape[0], len(sensors), mean.shape[1]))
        H[:, :, :n] = rows
        residual = wrap_columns(values - outputs, angle_rows)
        if iteration:
            residual = residual - (rows @ (prior - point)[:, :, None])[:, :, 0]
        cross = cov @ np.swapaxes(H, 1, 2)
        innovation_cov = H @ cross + noise
        if used is None:
            used, rejected = gate.select(event, values, residual, innovation_cov)
        correction = correct(
            mean, cov, residual, cross, innovation_cov, event.variances, used, rejected, H
        )
        if first is None:
            first = correction
        point = correction.mean[:, :n]
    if iterations == 1:
        return correction
    # The innovation statistics are those of the prediction, before any iteration.
    return dataclasses.replace(
        correction,
        innovation=first.innovation,
        innovation_cov=first.innovation_cov,
        nis=first.nis,
    )
