"""What a filter is asked to do: one frozen, checked record of its options per filter.

:func:`agv.filters.ekf` and :func:`agv.filters.ukf` take their options as keyword
arguments, for the reader; each call packs them into an :class:`EkfOptions` or a
:class:`UkfOptions`, which checks every one of them once, and the result keeps that record
(:attr:`agv.filters.result.FilterResult.options`). :class:`FilterOptions` holds what every
filter of the package shares (a particle filter would add its own fields the same way).
"""

from __future__ import annotations

from collections.abc import Mapping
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
        Gaussian-sum components of the prior along the heading; 1 is a single Gaussian.
    store : {"all", "smoother", "grid"}
    lateral_components : int
        Components along ``y`` of each heading component (:func:`agv.filters.mixture.split_prior`).
    reopen : int or None
        Consecutive samples of a sensor outside the gate after which its gate opens
        (:class:`agv.filters.gate.ReopeningGate`); None: never. Needs a gate.
    clutter : tuple of (str, float) pairs, or None
        Sorted ``(sensor, density)`` pairs: a Gaussian sum's components are then gated each
        on its own and a rejected sample weighs a component by its sensor's clutter
        density (:func:`agv.filters.mixture.clutter_log_likelihood`), per unit of the
        reading; None: the mixture is gated as a whole. Needs a gate and a Gaussian sum; a
        mapping is accepted.
    merge : float or None
        Merge a Gaussian sum's components closer than this symmetric Kullback-Leibler
        divergence after every grid step (:mod:`agv.filters.reduction`); None: never.
    prune : float or None
        Drop a Gaussian sum's components lighter than this weight, in (0, 1), after every
        grid step; None: never.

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
    lateral_components: int = 1
    reopen: int | None = None
    clutter: tuple[tuple[str, float], ...] | None = None
    merge: float | None = None
    prune: float | None = None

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
        lateral = count(self.lateral_components, "lateral_components")
        object.__setattr__(self, "lateral_components", lateral)
        self._check_robustness()

    def _check_robustness(self) -> None:
        """The options that keep a gate from locking the filter out, and a sum small."""
        if self.reopen is not None:
            if self.gate is None:
                raise ValueError("reopen opens a gate again: it needs a gate (gate is None)")
            object.__setattr__(self, "reopen", count(self.reopen, "reopen"))
        if self.clutter is not None:
            object.__setattr__(self, "clutter", _densities(self.clutter))
            if self.gate is None:
                raise ValueError("clutter weighs rejected samples: it needs a gate (gate is None)")
        sum_only = {"clutter": self.clutter, "merge": self.merge, "prune": self.prune}
        for name, value in sum_only.items():
            if value is not None and self.mixture_size == 1:
                raise ValueError(f"{name} applies to a Gaussian sum: it needs components > 1")
        if self.merge is not None:
            object.__setattr__(self, "merge", positive(self.merge, "merge"))
        if self.prune is not None:
            if not 0 < real(self.prune, "prune") < 1:
                raise ValueError(f"prune must be a weight in (0, 1) or None, got {self.prune}")
            object.__setattr__(self, "prune", float(self.prune))

    @property
    def mixture_size(self) -> int:
        """``K``: the Gaussian-sum components of the prior, heading times lateral."""
        return self.components * self.lateral_components

    @property
    def reduces(self) -> bool:
        """Whether a Gaussian sum is pruned or merged (its components then change)."""
        return self.merge is not None or self.prune is not None

    @property
    def gate_threshold(self) -> float:
        """``chi2.ppf(gate, 1)``: a sample whose squared innovation exceeds this many of its
        variances is rejected; infinite without a gate."""
        return np.inf if self.gate is None else float(chi2.ppf(self.gate, 1))


def _densities(clutter: object) -> tuple[tuple[str, float], ...]:
    """``clutter`` (a mapping or pairs of sensor and density) as sorted, checked pairs."""
    pairs = clutter.items() if isinstance(clutter, Mapping) else clutter
    try:
        pairs = sorted((name, value) for name, value in pairs)
    except (TypeError, ValueError):
        raise TypeError("clutter must map sensor names to densities") from None
    for name, value in pairs:
        if not isinstance(name, str):
            raise TypeError(f"clutter's sensors must be names, got {name!r}")
        positive(value, f"clutter[{name!r}]")
    return tuple((name, float(value)) for name, value in pairs)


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
