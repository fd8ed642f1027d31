"""The checked inputs of a filter run: measurements, scenario, start, model and timeline.

:func:`prepare` checks a filter's arguments once and puts them in the shape its loop over
the events wants (:class:`Problem`): a runs axis always in front, the timeline built, the
model chosen and, for a Gaussian sum, the prior split into its components, stacked as runs
(:func:`agv.filters.mixture.split_prior`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv._checks import finite_array
from agv.filters.augmented import augmented_prior
from agv.filters.mixture import Mixture, split_prior
from agv.filters.options import FilterOptions
from agv.filters.system import AgvSystem, FilterScenario, System
from agv.filters.timeline import Timeline, build_timeline
from agv.measurements import Measurements
from agv.params import VehicleParams


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything a filter's loop needs, checked, with a runs axis always in front.

    Attributes
    ----------
    scenario : FilterScenario
    system : System
    timeline : Timeline
    values : numpy.ndarray, shape (R, n)
        The samples of every run (R = 1 for a single run), NaN where missing; for a
        Gaussian sum, of every component of every run (R = runs x K, run-major).
    batch : bool
        Whether the measurements were a batch (the results keep the runs axis).
    x0 : numpy.ndarray, shape (R, n_x)
        Initial means (of the components, for a Gaussian sum).
    P0 : numpy.ndarray, shape (n_x, n_x)
        Initial covariance (of each component, for a Gaussian sum).
    Q : numpy.ndarray, shape (m, m)
        Input-noise covariance.
    gate_threshold : float
        ``chi2.ppf(gate, 1)``, infinite without a gate (:mod:`agv.filters.gate`).
    mixture : Mixture or None
        How the runs form Gaussian sums; None for a single Gaussian.
    """

    scenario: FilterScenario
    system: System
    timeline: Timeline
    values: NDArray[np.float64]
    batch: bool
    x0: NDArray[np.float64]
    P0: NDArray[np.float64]
    Q: NDArray[np.float64]
    gate_threshold: float
    mixture: Mixture | None

    @property
    def runs(self) -> int:
        """``R``, the stacked runs the loop filters at once."""
        return self.values.shape[0]

    @property
    def augmented_size(self) -> int:
        """``n_a``: the states and the input noise (:mod:`agv.filters.augmented`)."""
        return self.system.state_size + self.system.noise_size

    def prior(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The augmented prior of every run, ``(x0, 0)`` and ``blockdiag(P0, Q)``."""
        return augmented_prior(self.x0, self.P0, self.Q)


def prepare(
    measurements: Measurements,
    scenario: FilterScenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None,
    system: System | None,
    options: FilterOptions,
) -> Problem:
    """Check a filter's data and model and build its timeline; see :func:`agv.filters.ekf`.

    ``options`` are already checked (:mod:`agv.filters.options`); with a system of one's
    own, the AGV's model options (method, variant, slips) must keep their defaults.

    Raises
    ------
    TypeError, ValueError
        Naming the argument that is wrong and why.
    """
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")
    if not isinstance(scenario, FilterScenario):
        raise TypeError(
            "scenario must be a scenario (an agv.scenario.Scenario, or anything with the "
            f"attributes of agv.filters.system.FilterScenario), got {type(scenario).__name__}"
        )
    system = _system(scenario, system, options)
    n = system.state_size
    batch = measurements.runs is not None
    values = measurements.values.reshape(-1, len(measurements))
    x0 = initial_means(x0, values.shape[0], n, batch)
    P0 = initial_covariance(scenario.P0 if P0 is None else P0, n)
    Q = np.asarray(scenario.input_noise_cov, dtype=float)
    if Q.shape != (system.noise_size,) * 2:
        raise ValueError(
            f"scenario.input_noise_cov must be {system.noise_size}x{system.noise_size} for this "
            f"system, got shape {Q.shape}"
        )
    timeline = build_timeline(scenario, measurements, options.timing)
    mixture = None
    if options.mixture_size > 1:
        x0, P0, mixture = split_prior(x0, P0, options.components, batch, options.lateral_components)
        values = np.repeat(values, options.mixture_size, axis=0)
    return Problem(
        scenario=scenario,
        system=system,
        timeline=timeline,
        values=values,
        batch=batch,
        x0=x0,
        P0=P0,
        Q=Q,
        gate_threshold=options.gate_threshold,
        mixture=mixture,
    )


def _system(scenario: FilterScenario, system: System | None, options: FilterOptions) -> System:
    """The model: the one given, or the AGV of ``scenario.params`` with the options'."""
    if system is not None:
        if (options.method, options.variant, options.slips) != ("rk4", "derived", ()):
            raise ValueError(
                "method, variant and slips configure the AGV model; with a system of your own "
                "leave them at their defaults"
            )
        return system
    params = getattr(scenario, "params", None)
    if not isinstance(params, VehicleParams):
        raise TypeError(
            "scenario has no VehicleParams (params) to build the AGV's model from: pass the "
            "model as system="
        )
    return AgvSystem(params, options.method, options.variant, frozenset(options.slips))


def initial_means(x0: ArrayLike, runs: int, n: int, batch: bool) -> NDArray[np.float64]:
    """``x0`` checked and broadcast to one mean per run, shape (runs, n)."""
    array = np.asarray(x0, dtype=float) if not isinstance(x0, str) else None
    if array is None or array.ndim not in (1, 2):
        raise ValueError(f"x0 must have shape ({n},) or (runs, {n}), got {np.shape(x0)}")
    if array.ndim == 2 and not batch:
        raise ValueError(
            f"x0 has shape {array.shape}, a batch of initial means, but the measurements are "
            "those of a single run"
        )
    shape = (runs, n) if array.ndim == 2 else (n,)
    array = finite_array(array, "x0", shape)
    return np.broadcast_to(array, (runs, n)).copy()


def initial_covariance(P0: ArrayLike, n: int) -> NDArray[np.float64]:
    """``P0`` checked: finite, (n, n), symmetric and positive definite."""
    matrix = finite_array(P0, "P0", (n, n))
    if not np.allclose(matrix, matrix.T, rtol=0, atol=1e-12 * max(np.abs(matrix).max(), 1.0)):
        raise ValueError("P0 must be symmetric")
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        raise ValueError("P0 must be positive definite") from None
    return matrix
