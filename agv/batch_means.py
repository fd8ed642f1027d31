"""The mean of a long, autocorrelated series with an honest interval: batch means.

A filter's NEES or NIS along one run are not independent from one time to the next (an
error lasts), so the textbook interval of a mean of independent terms is too narrow. The
method of batch means cuts the series into consecutive blocks long enough for their means
to be nearly independent, and takes Student's interval over the block means.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student

from agv._checks import count


def mean_interval(
    values: ArrayLike, blocks: int = 20, probability: float = 0.95
) -> tuple[float, float, float]:
    """The mean of ``values`` and its interval by ``blocks`` batch means.

    Parameters
    ----------
    values : array_like, shape (n,)
        The series in time order; NaN entries are left out of their block.
    blocks : int
        Number of consecutive blocks, at least 2; the last ``n % blocks`` values are
        spread over the blocks by ``numpy.array_split``.
    probability : float
        Coverage of the interval.

    Returns
    -------
    mean, low, high : float
        The mean of the block means and Student's interval with ``blocks - 1`` degrees of
        freedom.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1:
        raise ValueError(f"values must be 1-D, got shape {values.shape}")
    if count(blocks, "blocks") < 2 or values.size < blocks:
        raise ValueError(f"blocks must be at least 2 and at most len(values), got {blocks}")
    if not 0 < probability < 1:
        raise ValueError(f"probability must be in (0, 1), got {probability}")
    means = np.array([np.nanmean(part) for part in np.array_split(values, blocks)])
    centre = float(means.mean())
    half = float(
        student.ppf(0.5 + probability / 2, blocks - 1) * means.std(ddof=1) / np.sqrt(blocks)
    )
    return centre, centre - half, centre + half
