"""Which samples an update uses: the innovation gate.

An update asks its gate, with the event, its samples and their innovations, which of them
to use (:class:`Gate`). The filters' gate is :class:`ChiSquareGate`, a chi-square
test on each sample (:func:`select_samples`); a Gaussian sum's gate decides for the whole
mixture (:class:`agv.filters.mixture.MixtureGate`). Another outlier policy is another
class with the same method: it is made once per filter call, so it may keep what it needs
from one event to the next (for example the count of a sensor's consecutive rejections).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from agv.filters.timeline import Event


class Gate(Protocol):
    """What an update asks: which samples of the event to use, and which were refused."""

    def select(
        self, event: Event, values: NDArray, innovation: NDArray, innovation_cov: NDArray
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(used, rejected)``, boolean arrays of the shape of ``values`` (R, k).

        ``event`` is the update's (its time and sensors), ``values`` are its samples (NaN
        where missing), ``innovation`` their innovations ``z - z_hat`` (angles wrapped) and
        ``innovation_cov`` the stacked ``S``, (R, k, k).
        """
        ...


def select_samples(
    values: NDArray[np.float64],
    innovation: NDArray[np.float64],
    innovation_cov: NDArray[np.float64],
    threshold: float,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Which samples to use: present (not NaN) and inside the gate.

    A sample is rejected when its squared innovation exceeds ``threshold`` times its own
    innovation variance ``S_ii``: a chi-square test with one degree of freedom per sample,
    so that one bad sample does not take the good ones of its event down with it.

    Returns
    -------
    used, rejected : numpy.ndarray of bool, shape (R, k)
    """
    present = ~np.isnan(values)
    if np.isinf(threshold):
        return present, np.zeros_like(present)
    variance = np.diagonal(innovation_cov, axis1=-2, axis2=-1)
    rejected = present & (innovation**2 > threshold * variance)  # False where NaN
    return present & ~rejected, rejected


@dataclass(frozen=True)
class ChiSquareGate:
    """The chi-square test of each sample (:func:`select_samples`) at ``threshold``
    (``chi2.ppf(gate, 1)``; infinite: every present sample is used)."""

    threshold: float

    def select(
        self, event: Event, values: NDArray, innovation: NDArray, innovation_cov: NDArray
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """See :meth:`Gate.select`; the test needs nothing of the event."""
        return select_samples(values, innovation, innovation_cov, self.threshold)
