"""What a filter is asked to do: one frozen, checked record of its options per filter.

:func:`agv.filters.ekf` and :func:`agv.filters.ukf` take their options as keyword
arguments, for the reader; each call packs them into an :class:`EkfOptions` or a
:class:`UkfOptions`, which checks every one of them once, and the result keeps that record
(:attr:`agv.filters.result.FilterResult.options`). :class:`FilterOptions` holds what every
filter of the package shares (a particle filter would add its own fields the same way).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.stats import chi2

from agv._checks import count, positive, real
from agv.filters.presets import COMPONENTS, GATE
from agv.filters.system import check_slips
from agv.filters.timeline import TIMINGS, Timing
from agv.model import Method, Variant, check_method, check_variant

#: What a run keeps: every event's moments ("all"; "smoother" keeps the same, what a
#: smoother needs), or only the grid's moments and every event's innovations ("grid").
Store = Literal["all", "smoother", "grid"]
STORES = ("all", "smoother", "grid")


@dataclass(frozen=True)
class FilterOptions:
    """The options every filter takes; see :func:`agv.filters.ekf` for their meaning.

    Attributes
    ----------
    method : {"rk4", "euler"}
    timing : {"exact", "tick"}
    variant : {"derived", "report"}
    slips : tuple of str
        Sorted, from :data:`agv.filters.system.SLIPS`.
    gate : float or None
        The gate's probability, in (0, 1), or None for no gate.
    components : int
        Gaussian-sum components of the prior; 1 is a single Gaussian.
    store : {"all", "smoother", "grid"}

    Raises
    ------
    TypeError, ValueError
        For an option of the wrong type or value; the message names it.
    """

    method: Method = "rk4"
    timing: Timing = "exact"
    variant: Variant = "derived"
    slips: tuple[str, ...] = ()
    gate: float | None = GATE
    components: int = COMPONENTS
    store: Store = "all"

    def __post_init__(self) -> None:
        check_method(self.method)
        if self.timing not in TIMINGS:
            raise ValueError(f"timing must be one of {TIMINGS}, got {self.timing!r}")
        check_variant(self.variant)
        object.__setattr__(self, "slips", tuple(sorted(check_slips(self.slips))))
        if self.gate is not None:
            if not 0 < real(self.gate, "gate") < 1:
                raise ValueError(f"gate must be a probability in (0, 1) or None, got {self.gate}")
            object.__setattr__(self, "gate", float(self.gate))
        object.__setattr__(self, "components", count(self.components, "components"))
        if self.store not in STORES:
            raise ValueError(f"store must be one of {STORES}, got {self.store!r}")

    @property
    def gate_threshold(self) -> float:
        """``chi2.ppf(gate, 1)``: a sample whose squared innovation exceeds this many of its
        variances is rejected; infinite without a gate."""
        return np.inf if self.gate is None else float(chi2.ppf(self.gate, 1))


@dataclass(frozen=True)
class EkfOptions(FilterOptions):
    """:class:`FilterOptions` and the EKF's own: ``iterations``, the Gauss-Newton
    iterations of each update (1 is the plain EKF)."""

    iterations: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "iterations", count(self.iterations, "iterations"))


@dataclass(frozen=True)
class UkfOptions(FilterOptions):
    """:class:`FilterOptions` and the UKF's own: ``alpha``, ``beta`` and ``kappa`` of the
    scaled unscented transform (:func:`agv.unscented.unscented_weights`)."""

    alpha: float = 1.0
    beta: float = 2.0
    kappa: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "alpha", positive(self.alpha, "alpha"))
        object.__setattr__(self, "beta", real(self.beta, "beta"))
        object.__setattr__(self, "kappa", real(self.kappa, "kappa"))
