"""What the filters and smoothers return.

Every array of a single run keeps its natural shape; a batch adds a leading runs axis to
every array that depends on the data (``x``, ``P``, the event moments, innovations), not
to those that describe the timeline (``t``, the event times and sensors).

The filters work on the *augmented* state ``x^a = (x, w)``: the six vehicle states and the
two torque noises of the current grid step (see :mod:`agv.filters.timeline`), ``n_a = 8``.
The event arrays hold those moments; ``x`` and ``P`` on the grid are the vehicle's part.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agv.scenario import Scenario


@dataclass(frozen=True, eq=False)
class Events:
    """Every event of a filter run (``J`` events, at most ``m`` samples in one).

    Attributes
    ----------
    time : numpy.ndarray, shape (J,)
        Event times, s.
    fresh_noise : numpy.ndarray of bool, shape (J,)
        Grid times, where a new step's input noise enters the augmented state.
    sensors : numpy.ndarray of str, shape (J, m)
        The sensor of each sample of each event, ``""`` where an event has fewer.
    predicted_mean, filtered_mean : numpy.ndarray, shape (..., J, n_a)
        Augmented mean before and after the event's update (equal if it has no samples).
    predicted_cov, filtered_cov : numpy.ndarray, shape (..., J, n_a, n_a)
        The same for the covariance.
    cross_cov : numpy.ndarray or None, shape (..., J, n_a, n_a)
        ``Cov(x^a_(j-1), x^a_j)`` under the prediction from the previous event's filtered
        distribution, what a smoother needs (zero for the first event). For the EKF it is
        ``P_(j-1|j-1) A_j^T``. ``None`` for a Gaussian sum (its components hold theirs).
    transition : numpy.ndarray or None, shape (..., J, n_a, n_a)
        The EKF's Jacobian ``A_j`` of the augmented prediction from event ``j - 1`` to ``j``
        (identity for the first event); ``None`` for the UKF and for a Gaussian sum.
    innovation : numpy.ndarray, shape (..., J, m)
        ``z - h(x)`` of each sample (angles wrapped), NaN where a sample was not used
        (missing, rejected by the gate, or padding).
    innovation_cov : numpy.ndarray, shape (..., J, m, m)
        The stacked innovation covariance ``S`` of each update, over the samples used (the
        rows of unused samples hold only their variance, off-diagonals zero).
    used : numpy.ndarray of bool, shape (..., J, m)
        Which samples took part in the update.
    rejected : numpy.ndarray of bool, shape (..., J, m)
        Which samples the innovation gate refused.
    nis : numpy.ndarray, shape (..., J)
        Normalised innovation squared ``z~^T S^-1 z~`` over the samples used (0 if none).
    dof : numpy.ndarray of int, shape (..., J)
        Its degrees of freedom: the number of samples used.
    log_likelihood : numpy.ndarray, shape (..., J)
        ``log N(z~; 0, S)`` of the samples used (0 if none): summed over the events, the
        log-likelihood of the data under the filter's predictions.
    """

    time: NDArray[np.float64]
    fresh_noise: NDArray[np.bool_]
    sensors: NDArray[np.str_]
    predicted_mean: NDArray[np.float64]
    predicted_cov: NDArray[np.float64]
    filtered_mean: NDArray[np.float64]
    filtered_cov: NDArray[np.float64]
    cross_cov: NDArray[np.float64] | None
    transition: NDArray[np.float64] | None
    innovation: NDArray[np.float64]
    innovation_cov: NDArray[np.float64]
    used: NDArray[np.bool_]
    rejected: NDArray[np.bool_]
    nis: NDArray[np.float64]
    dof: NDArray[np.int64]
    log_likelihood: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class FilterResult:
    """The estimate of a filter on the scenario's grid, and every event behind it.

    Attributes
    ----------
    name : str
        ``"ekf"`` or ``"ukf"``.
    scenario : Scenario
        The scenario whose measurements were filtered.
    settings : dict
        The settings the filter ran with (method, timing, variant, slips, gate, ...).
    t : numpy.ndarray, shape (K + 1,)
        The scenario's grid, s; equal to ``Run.t``, so that ``x - run.x`` is the error.
    x : numpy.ndarray, shape (..., K + 1, 6)
        Filtered state at each grid time (after the samples at that time).
    P : numpy.ndarray, shape (..., K + 1, 6, 6)
        Its covariance.
    grid_events : numpy.ndarray of int, shape (K + 1,)
        Index of each grid time's event in :attr:`events`.
    events : Events
        Every event.
    sqrt_fallbacks : numpy.ndarray of int, shape (...)
        How many times the covariance had no Cholesky factor and the sigma points came from
        a symmetric eigen-decomposition instead (UKF; always 0 for the EKF).
    components : FilterResult or None
        For a Gaussian sum (``components > 1``): the components' own filter runs, as one
        batch of ``runs x K`` (run-major); ``None`` otherwise.
    weights : numpy.ndarray or None, shape (..., K, J)
        For a Gaussian sum: each component's weight after each event.
    """

    name: str
    scenario: Scenario
    settings: dict[str, Any]
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    grid_events: NDArray[np.int64]
    events: Events
    sqrt_fallbacks: NDArray[np.int64] = field(default_factory=lambda: np.zeros((), dtype=int))
    components: FilterResult | None = None
    weights: NDArray[np.float64] | None = None

    @property
    def runs(self) -> int | None:
        """Number of runs of a batch, ``None`` for a single run."""
        return None if self.x.ndim == 2 else int(self.x.shape[0])


@dataclass(frozen=True, eq=False)
class SmootherResult:
    """A smoothed estimate on the scenario's grid.

    Attributes
    ----------
    name : str
        ``"rts"`` or ``"urts"``.
    filter : FilterResult
        The forward pass it smoothed.
    t : numpy.ndarray, shape (K + 1,)
        The grid, s.
    x : numpy.ndarray, shape (..., K + 1, 6)
        Smoothed state, given every sample of the run.
    P : numpy.ndarray, shape (..., K + 1, 6, 6)
        Its covariance.
    event_mean : numpy.ndarray, shape (..., J, n_a)
        Smoothed augmented mean at every event.
    event_cov : numpy.ndarray, shape (..., J, n_a, n_a)
        Its covariance.
    """

    name: str
    filter: FilterResult
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    event_mean: NDArray[np.float64]
    event_cov: NDArray[np.float64]

    @property
    def scenario(self) -> Scenario:
        """The scenario of the filtered run."""
        return self.filter.scenario

    @property
    def runs(self) -> int | None:
        """Number of runs of a batch, ``None`` for a single run."""
        return self.filter.runs
