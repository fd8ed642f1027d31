"""Checks of scalar arguments shared by the modules: each names the argument it rejects."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def real(value: object, name: str) -> float:
    """``value`` as a float: TypeError if it is not a real number, ValueError if infinite."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def positive(value: object, name: str) -> float:
    """``value`` as a positive float: the errors of :func:`real`, or ValueError if not > 0."""
    value = real(value, name)
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value}")
    return value


def count(value: object, name: str) -> int:
    """``value`` as an int of at least 1: TypeError if it is not an integer, ValueError if
    it is below 1."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
    if value < 1:
        raise ValueError(f"{name} must be at least 1, got {value}")
    return int(value)


def positive_integer(value: object, name: str) -> int:
    """``value`` as an int of at least 1; ValueError for anything else, naming it."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def finite_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``value`` as a new float array of ``shape``: TypeError if it is not numbers,
    ValueError if its shape is other or an entry is NaN or infinite."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of real numbers") from error
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return array
