"""What the filters and smoothers return.

Every array of a single run keeps its natural shape; a batch adds a leading runs axis to
every array that depends on the data (``x``, ``P``, the event moments, innovations), not
to those that describe the timeline (``t``, the event times and sensors).

The filters work on the *augmented* state ``x^a = (x, w)``: the states and the input noises
of the current grid step (see :mod:`agv.filters.augmented`); for the AGV its six states and
two torque noises, ``n_a = 8``. The event arrays hold those moments; ``x`` and ``P`` on the
grid are the states' part.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from agv.filters.options import FilterOptions
from agv.filters.system import FilterScenario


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
    records : numpy.ndarray of int, shape (J, m)
        The index in the measurement stream of each sample of each event, -1 where an
        event has fewer (:meth:`by_record` lays an event array out record by record).
    predicted_mean, filtered_mean : numpy.ndarray, shape (..., J, n_a)
        Augmented mean before and after the event's update (equal if it has no samples).
    predicted_cov, filtered_cov : numpy.ndarray, shape (..., J, n_a, n_a)
        The same for the covariance.
    cross_cov : numpy.ndarray or None, shape (..., J, n_a, n_a)
        ``Cov(x^a_(j-1), x^a_j)`` under the prediction from the previous event's filtered
        distribution, what a smoother needs (zero for the first event). For the EKF it is
        ``P_(j-1|j-1) A_j^T``. ``None`` for a Gaussian sum (its components hold theirs).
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
    records: NDArray[np.int64]
    predicted_mean: NDArray[np.float64]
    predicted_cov: NDArray[np.float64]
    filtered_mean: NDArray[np.float64]
    filtered_cov: NDArray[np.float64]
    cross_cov: NDArray[np.float64] | None
    innovation: NDArray[np.float64]
    innovation_cov: NDArray[np.float64]
    used: NDArray[np.bool_]
    rejected: NDArray[np.bool_]
    nis: NDArray[np.float64]
    dof: NDArray[np.int64]
    log_likelihood: NDArray[np.float64]

    def by_record(self, values: NDArray) -> NDArray:
        """An array of the events' samples, shape (..., J, m), laid out record by record
        in the measurement stream's order, shape (..., n)."""
        present = self.records >= 0
        laid = np.zeros((*values.shape[:-2], int(present.sum())), dtype=values.dtype)
        laid[..., self.records[present]] = values[..., present]
        return laid


@dataclass(frozen=True, eq=False)
class FilterResult:
    """The estimate of a filter on the scenario's grid, and every event behind it.

    Attributes
    ----------
    name : str
        ``"ekf"``, ``"iekf"`` (more than one iteration) or ``"ukf"``.
    scenario : FilterScenario
        The scenario whose measurements were filtered.
    options : FilterOptions
        The options the filter ran with (an :class:`agv.filters.options.EkfOptions` or
        ``UkfOptions``): among them ``timing`` and ``components``, the number of
        Gaussian-sum components (1 for a single Gaussian).
    angle_states : tuple of int
        The states that are angles, compared on the circle (the model's).
    t : numpy.ndarray, shape (K + 1,)
        The scenario's grid, s; equal to ``Run.t``, so that ``x - run.x`` is the error.
    x : numpy.ndarray, shape (..., K + 1, n)
        Filtered state at each grid time (after the samples at that time).
    P : numpy.ndarray, shape (..., K + 1, n, n)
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
    scenario: FilterScenario
    options: FilterOptions
    angle_states: tuple[int, ...]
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
    x : numpy.ndarray, shape (..., K + 1, n)
        Smoothed state, given every sample of the run.
    P : numpy.ndarray, shape (..., K + 1, n, n)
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
    def scenario(self) -> FilterScenario:
        """The scenario of the filtered run."""
        return self.filter.scenario

    @property
    def angle_states(self) -> tuple[int, ...]:
        """The states that are angles (the filter's)."""
        return self.filter.angle_states

    @property
    def runs(self) -> int | None:
        """Number of runs of a batch, ``None`` for a single run."""
        return self.filter.runs
