"""Variations on a scenario: without input noise, with scaled or grid-held inputs.

The case study's trajectory is very sensitive to its steering input. The functions here
build the variants of a :class:`agv.scenario.Scenario` that show how much: the same case
without input noise (so that a change of the input is seen alone), with the steering
torque scaled, or with the nominal inputs held over each filter step as the filters hold
them; :func:`steering_sweep` runs a family of scaled cases and collects their end points.

Each variant is a new frozen scenario made with :func:`dataclasses.replace`; nothing here
changes the scenario it is given.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv.model import Variant
from agv.scenario import InputProfile, Scenario
from agv.simulation import simulate


def without_input_noise(scenario: Scenario) -> Scenario:
    """The scenario with zero input noise: the nominal torques are applied exactly."""
    return dataclasses.replace(scenario, input_noise_cov=np.zeros((2, 2)))


def with_steering_scaled(scenario: Scenario, factor: float) -> Scenario:
    """The scenario with every steering torque ``tau_psi`` multiplied by ``factor``.

    Parameters
    ----------
    scenario : Scenario
        The case to vary; its drive torque, noise and sensors are kept.
    factor : float
        Scale of the steering torque: 1.01 makes every pulse 1 % stronger.

    Returns
    -------
    Scenario
    """
    inputs = scenario.inputs
    values = np.array(inputs.values)
    values[:, 1] *= float(factor)
    return dataclasses.replace(scenario, inputs=InputProfile(inputs.breakpoints, values))


def with_inputs_held(scenario: Scenario) -> Scenario:
    """The scenario with its nominal inputs sampled at each filter step's start and held.

    These are the torques the filters assume (:attr:`agv.simulation.Run.u_nominal`): a
    profile edge inside a step moves to the next grid point, so the report's steering
    pulse on [0.58, 1.84) s becomes a pulse on [0.60, 1.85) s on the 0.05 s grid.

    Returns
    -------
    Scenario
        Its inputs change value only at grid points.
    """
    starts = scenario.grid[:-1]
    held = InputProfile(starts, scenario.inputs(starts))
    return dataclasses.replace(scenario, inputs=held)


@dataclass(frozen=True, eq=False)
class SteeringSweep:
    """Runs of a scenario without input noise, with its steering torque scaled.

    Attributes
    ----------
    factors : numpy.ndarray, shape (n,)
        The scale factors of the steering torque.
    t : numpy.ndarray, shape (k,)
        The filter grid, s.
    states : numpy.ndarray, shape (n, k, 6)
        True states on the grid for each factor.
    reference_states : numpy.ndarray, shape (k, 6)
        True states on the grid with the steering as given (factor 1).
    """

    factors: NDArray[np.float64]
    t: NDArray[np.float64]
    states: NDArray[np.float64]
    reference_states: NDArray[np.float64]

    @property
    def percent(self) -> NDArray[np.float64]:
        """Change of the steering torque, ``100 (factor - 1)``, %."""
        return 100.0 * (self.factors - 1.0)

    @property
    def end_points(self) -> NDArray[np.float64]:
        """Final ``(x, y)`` of the front axle midpoint for each factor, m, shape (n, 2)."""
        return self.states[:, -1, :2]

    @property
    def reference(self) -> NDArray[np.float64]:
        """Final ``(x, y)`` with the steering as given, m, shape (2,)."""
        return self.reference_states[-1, :2]

    @property
    def distance(self) -> NDArray[np.float64]:
        """Distance of each end point from :attr:`reference`, m, shape (n,)."""
        return np.linalg.norm(self.end_points - self.reference, axis=-1)


def steering_sweep(
    scenario: Scenario,
    factors: ArrayLike | Sequence[float],
    *,
    variant: Variant = "derived",
) -> SteeringSweep:
    """Run ``scenario`` without input noise for each scale of its steering torque.

    Parameters
    ----------
    scenario : Scenario
        The case; its input noise is removed (:func:`without_input_noise`), so each run is
        deterministic and differs from the reference by the input change alone.
    factors : array_like, shape (n,)
        Scale factors of the steering torque (:func:`with_steering_scaled`).
    variant : {"derived", "report"}
        Equations of motion.

    Returns
    -------
    SteeringSweep
    """
    factors = np.asarray(factors, dtype=float)
    if factors.ndim != 1 or not np.all(np.isfinite(factors)):
        raise ValueError("factors must be a 1-D array of finite numbers")
    noiseless = without_input_noise(scenario)
    reference = simulate(noiseless, 0, variant=variant)
    states = [
        simulate(with_steering_scaled(noiseless, factor), 0, variant=variant).x
        for factor in factors
    ]
    return SteeringSweep(
        factors=factors,
        t=reference.t,
        states=np.reshape(states, (factors.size, *reference.x.shape)),
        reference_states=reference.x,
    )
