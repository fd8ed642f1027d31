"""The checked inputs of a filter run: measurements, scenario, start, model and timeline."""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import chi2

from agv._checks import finite_array, real
from agv.filters.system import AgvSystem, System
from agv.filters.timeline import Timeline, Timing, build_timeline
from agv.measurements import Measurements
from agv.scenario import Scenario


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything a forward pass needs, checked, with a runs axis always in front.

    Attributes
    ----------
    scenario : Scenario
    system : System
    timeline : Timeline
    values : numpy.ndarray, shape (R, n)
        The samples of every run (R = 1 for a single run), NaN where missing.
    batch : bool
        Whether the measurements were a batch (the results keep the runs axis).
    x0 : numpy.ndarray, shape (R, 6)
        Initial means.
    P0 : numpy.ndarray, shape (6, 6)
        Initial covariance.
    Q : numpy.ndarray, shape (2, 2)
        Input-noise covariance.
    gate : float or None
        Probability of the innovation gate, or None for no gate.
    gate_threshold : float
        ``chi2.ppf(gate, 1)``: a sample whose squared innovation exceeds this many of its
        variances ``S_ii`` is rejected (infinite without a gate).
    """

    scenario: Scenario
    system: System
    timeline: Timeline
    values: NDArray[np.float64]
    batch: bool
    x0: NDArray[np.float64]
    P0: NDArray[np.float64]
    Q: NDArray[np.float64]
    gate: float | None
    gate_threshold: float

    @property
    def runs(self) -> int:
        return self.values.shape[0]

    @property
    def augmented_size(self) -> int:
        return self.system.state_size + self.system.noise_size


def prepare(
    measurements: Measurements,
    scenario: Scenario,
    x0: ArrayLike,
    *,
    P0: ArrayLike | None,
    method: str,
    timing: Timing,
    variant: str,
    slips: Collection[str],
    gate: float | None,
    system: System | None,
) -> Problem:
    """Check a filter's arguments and build its timeline; see :func:`agv.filters.ekf`.

    Raises
    ------
    TypeError, ValueError
        Naming the argument that is wrong and why.
    """
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    if system is None:
        system = AgvSystem(scenario.params, method, variant, frozenset(slips))
    elif (method, variant, tuple(slips)) != ("rk4", "derived", ()):
        raise ValueError(
            "method, variant and slips configure the AGV model; with a system of your own "
            "leave them at their defaults"
        )
    n = system.state_size
    values = measurements.values.reshape(-1, len(measurements))
    runs = values.shape[0]
    x0 = initial_means(x0, runs, n, measurements.runs is not None)
    P0 = scenario.P0 if P0 is None else initial_covariance(P0, n)
    Q = np.asarray(scenario.input_noise_cov, dtype=float)
    if Q.shape != (system.noise_size,) * 2:
        raise ValueError(
            f"scenario.input_noise_cov must be {system.noise_size}x{system.noise_size} for this "
            f"system, got shape {Q.shape}"
        )
    threshold = np.inf
    if gate is not None:
        if not 0 < real(gate, "gate") < 1:
            raise ValueError(f"gate must be a probability in (0, 1) or None, got {gate}")
        threshold = float(chi2.ppf(gate, 1))
    return Problem(
        scenario=scenario,
        system=system,
        timeline=build_timeline(scenario, measurements, timing),
        values=values,
        batch=measurements.runs is not None,
        x0=x0,
        P0=P0,
        Q=Q,
        gate=None if gate is None else float(gate),
        gate_threshold=threshold,
    )


def single_gaussian_settings(
    problem: Problem, options: Mapping[str, Any], **specific: Any
) -> dict[str, Any]:
    """The settings a single-Gaussian filter run reports in its result.

    ``options`` are the model and timing options it was given (``method``, ``timing``,
    ``variant``, ``slips``), ``specific`` what belongs to one filter (the EKF's iterations,
    the UKF's alpha, beta and kappa); the gate and the angle states come from ``problem``.
    """
    return {
        **options,
        "slips": tuple(sorted(options["slips"])),
        "gate": problem.gate,
        **specific,
        "components": 1,
        "angle_states": problem.system.angle_states,
    }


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
