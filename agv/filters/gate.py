"""Which samples an update uses: the innovation gate.

An update asks its gate, with the event, its samples and their innovations, which of them
to use (:class:`Gate`). The filters' gate is :class:`ChiSquareGate`, a chi-square
test on each sample (:func:`select_samples`); a Gaussian sum's gate decides for the whole
mixture (:class:`agv.filters.mixture.MixtureGate`), or each component for itself with a
chi-square gate; :class:`ReopeningGate` around either opens a sensor's gate again after a
run of refusals, so that the gate cannot lock the filter out. Another outlier policy is another
class with the same method: it is made once per filter call, so it may keep what it needs
from one event to the next (for example the count of a sensor's consecutive rejections).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from agv._checks import count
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


class ReopeningGate:
    """A gate that cannot lock a sensor out: ``inner``'s decisions, except that after
    ``after`` consecutive samples of a sensor outside ``inner``'s gate, the sensor's next
    samples are used until one falls inside again.

    A gate trusts the filter's innovation variance. A filter that has lost its track (a
    start far off, a long outage) predicts the samples badly and its variance does not say
    so; then every sample is outside, the gate refuses them all, and the filter never
    learns it is wrong. Outliers rarely come ``after`` in a row (at a rate ``p`` of
    independent outliers, about ``p^after`` of the samples start such a run), so a long
    run of refusals is evidence against the filter rather than against the sensor.

    Parameters
    ----------
    inner : Gate
        The test of each sample (:class:`ChiSquareGate`, or a Gaussian sum's gate).
    after : int
        Consecutive samples of a sensor outside the gate that are refused; the next one
        outside is used.

    Notes
    -----
    The count is kept per stacked run and per sensor (by name), over the samples present:
    a missing sample neither counts nor resets the count, a sample inside the gate resets
    it. :meth:`reorder` follows a change of the stacked runs (a Gaussian sum's reduction).
    """

    def __init__(self, inner: Gate, after: int) -> None:
        self.inner = inner
        self.after = count(after, "after")
        self.outside_in_a_row: dict[str, NDArray[np.int64]] = {}

    def select(
        self, event: Event, values: NDArray, innovation: NDArray, innovation_cov: NDArray
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """See :meth:`Gate.select`."""
        used, rejected = self.inner.select(event, values, innovation, innovation_cov)
        present = ~np.isnan(values)
        used, rejected = used.copy(), rejected.copy()
        for column, sensor in enumerate(event.sensors):
            streak = self.outside_in_a_row.get(sensor)
            if streak is None:
                streak = np.zeros(values.shape[0], dtype=np.int64)
            outside = rejected[:, column].copy()
            reopen = outside & (streak >= self.after)
            used[:, column] |= reopen
            rejected[:, column] &= ~reopen
            here = present[:, column]
            self.outside_in_a_row[sensor] = np.where(here, np.where(outside, streak + 1, 0), streak)
        return used, rejected

    def reorder(self, rows: NDArray[np.intp]) -> None:
        """The stacked runs are now the old ones ``rows``: keep their counts."""
        self.outside_in_a_row = {s: c[rows] for s, c in self.outside_in_a_row.items()}
