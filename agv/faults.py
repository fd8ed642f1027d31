"""Bad data on purpose: spoil a run's (or a batch's) measurements, and count what breaks.

Three kinds of fault, each a pure function that returns new :class:`~agv.measurements.Measurements`
with the same times and sensors and changes nothing but the samples it says it changes:

* :func:`outliers`: a fraction of the samples of given sensors replaced by spurious values,
  off by a random amount of a few metres (a lidar return reflected off a shelf);
* :func:`dropouts`: a fraction of the samples of given sensors missing (NaN), at random;
* :func:`outage`: every sample of given sensors missing over a time window.

The random ones draw each run's spoils from a stream of its own: the caller passes a
:class:`numpy.random.Generator`, and run ``i`` of a batch draws from its ``i``-th child
(:meth:`numpy.random.Generator.spawn`), a single run from its first. So run ``i`` is spoiled
the same way in a batch of 40 runs and in one of 200, and a fresh
``numpy.random.default_rng(seed)`` spoils the same samples every time (the children are
``SeedSequence(seed, spawn_key=(i,))``). A caller that spoils runs ``i0, i1, ...`` of a
larger set on their own passes those runs' streams instead, a sequence of generators, one
per run. In a batch each run is spoiled on its own (different samples), with the same
fraction. Which samples a fault changed is :func:`changed`. What the spoiled data do to
the filters is :mod:`agv.robustness`.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np
from numpy.typing import NDArray

from agv._checks import real
from agv.measurements import Measurements

#: Spurious offsets of :func:`outliers` by default: between 1 and 5 m, either sign.
OFFSET = (1.0, 5.0)


def outliers(
    measurements: Measurements,
    rng: np.random.Generator | Sequence[np.random.Generator],
    *,
    sensors: Collection[str],
    fraction: float,
    offset: tuple[float, float] = OFFSET,
) -> Measurements:
    """Replace a fraction of the samples of some sensors by spurious values.

    In each run and for each sensor named, exactly ``round(fraction * m)`` of its ``m``
    present (not NaN) samples are chosen uniformly without replacement, and each chosen
    value ``z`` becomes ``z + s a`` with a sign ``s = +/-1`` of equal probability and a
    size ``a`` uniform in ``offset``. Nothing else changes.

    Parameters
    ----------
    measurements : Measurements
        One run or a batch.
    rng : numpy.random.Generator, or a sequence of them (one per run)
        Source of every draw: run ``i`` draws from ``rng.spawn(runs)[i]`` (see the module's
        docstring), or from ``rng[i]`` when a sequence is given.
    sensors : collection of str
        The sensors to spoil, each present in ``measurements`` (e.g. ``("x", "d_a")``).
    fraction : float
        In [0, 1].
    offset : (float, float)
        Smallest and largest size of the spurious offset, ``0 <= low <= high``, in the
        sensors' units (metres for the lidar).

    Returns
    -------
    Measurements

    Raises
    ------
    TypeError
        If ``measurements`` is not a Measurements or ``rng`` not a Generator (or a sequence
        of them, one per run).
    ValueError
        If ``sensors``, ``fraction`` or ``offset`` is not as described; the message names it.
    """
    streams = _streams(measurements, rng)
    sensors = _sensors(measurements, sensors)
    fraction = _fraction(fraction)
    low, high = _offset(offset)
    values = _runs_first(measurements)
    chosen = _choose(measurements, values, sensors, fraction, streams)
    records = len(measurements)
    sizes = np.stack([stream.uniform(low, high, size=records) for stream in streams])
    signs = np.where(np.stack([stream.random(records) for stream in streams]) < 0.5, -1.0, 1.0)
    values = np.where(chosen, values + signs * sizes, values)
    return _with_values(measurements, values)


def dropouts(
    measurements: Measurements,
    rng: np.random.Generator | Sequence[np.random.Generator],
    *,
    fraction: float,
    sensors: Collection[str] | None = None,
) -> Measurements:
    """Make a fraction of the samples of some sensors missing (NaN), at random.

    In each run and for each sensor, exactly ``round(fraction * m)`` of its ``m`` present
    samples are chosen uniformly without replacement and set to NaN, which the filters
    skip. Nothing else changes.

    Parameters
    ----------
    measurements : Measurements
        One run or a batch.
    rng : numpy.random.Generator, or a sequence of them (one per run)
        As for :func:`outliers`.
    fraction : float
        In [0, 1].
    sensors : collection of str, optional
        The sensors to spoil, each present in ``measurements``; all of them by default.

    Returns
    -------
    Measurements

    Raises
    ------
    TypeError
        If ``measurements`` is not a Measurements or ``rng`` not a Generator (or a sequence
        of them, one per run).
    ValueError
        If ``sensors`` or ``fraction`` is not as described; the message names it.
    """
    streams = _streams(measurements, rng)
    if sensors is None:
        sensors = measurements.sensor_names
    sensors = _sensors(measurements, sensors)
    values = _runs_first(measurements)
    chosen = _choose(measurements, values, sensors, _fraction(fraction), streams)
    return _with_values(measurements, np.where(chosen, np.nan, values))


def outage(
    measurements: Measurements, *, sensors: Collection[str], start: float, end: float
) -> Measurements:
    """Make every sample of some sensors missing (NaN) over ``start <= t < end``.

    Parameters
    ----------
    measurements : Measurements
        One run or a batch (every run loses the same samples).
    sensors : collection of str
        The sensors that go silent, each present in ``measurements``.
    start, end : float
        The window, s; finite, ``start < end``.

    Returns
    -------
    Measurements

    Raises
    ------
    TypeError
        If ``measurements`` is not a Measurements, or ``start`` or ``end`` not a number.
    ValueError
        If ``sensors`` is not as described or the window is empty or not finite.
    """
    _check_stream(measurements)
    sensors = _sensors(measurements, sensors)
    start, end = real(start, "start"), real(end, "end")
    if not start < end:
        raise ValueError(f"start must be before end, got start={start}, end={end}")
    inside = (measurements.times >= start) & (measurements.times < end)
    silent = inside & np.isin(measurements.sensors, sensors)
    return _with_values(measurements, np.where(silent, np.nan, _runs_first(measurements)))


def changed(before: Measurements, after: Measurements) -> NDArray[np.bool_]:
    """Which samples differ between two streams of the same records.

    A sample counts as changed if its value differs, or if it is missing in one stream
    and not in the other; two NaNs are equal.

    Returns
    -------
    numpy.ndarray of bool, the shape of ``before.values``

    Raises
    ------
    ValueError
        If the two do not have the same times, sensors and shape of values.
    """
    for name, stream in (("before", before), ("after", after)):
        if not isinstance(stream, Measurements):
            raise TypeError(f"{name} must be a Measurements, got {type(stream).__name__}")
    same = (
        np.array_equal(before.times, after.times)
        and np.array_equal(before.sensors, after.sensors)
        and before.values.shape == after.values.shape
    )
    if not same:
        raise ValueError("before and after must have the same times, sensors and runs")
    a, b = before.values, after.values
    return ~((a == b) | (np.isnan(a) & np.isnan(b)))


# Checks and helpers --------------------------------------------------------------------


def _check_stream(measurements: object) -> None:
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be a Measurements, got {type(measurements).__name__}")


def _streams(measurements: object, rng: object) -> list[np.random.Generator]:
    """One generator per run (a single run counts as one): ``rng``'s children, or the
    sequence given, checked."""
    _check_stream(measurements)
    runs = 1 if measurements.runs is None else measurements.runs
    if isinstance(rng, np.random.Generator):
        return rng.spawn(runs)
    if isinstance(rng, Sequence) and all(isinstance(g, np.random.Generator) for g in rng):
        if len(rng) != runs:
            raise ValueError(f"rng must hold one generator per run ({runs}), got {len(rng)}")
        return list(rng)
    raise TypeError(
        "rng must be a numpy.random.Generator (numpy.random.default_rng(seed)) or a sequence "
        f"of them, one per run; got {type(rng).__name__}"
    )


def _sensors(measurements: Measurements, sensors: object) -> tuple[str, ...]:
    """The named sensors, checked (a non-empty collection of names, each present in the
    stream), in the stream's canonical order."""
    if isinstance(sensors, str) or not isinstance(sensors, Collection) or not sensors:
        raise ValueError(f"sensors must be a non-empty collection of names, got {sensors!r}")
    missing = sorted(set(sensors) - set(measurements.sensor_names))
    if missing:
        raise ValueError(
            f"sensors must be among the stream's {measurements.sensor_names}, got {missing}"
        )
    return tuple(name for name in measurements.sensor_names if name in set(sensors))


def _fraction(fraction: object) -> float:
    value = real(fraction, "fraction")
    if not 0 <= value <= 1:
        raise ValueError(f"fraction must be in [0, 1], got {value}")
    return value


def _offset(offset: object) -> tuple[float, float]:
    try:
        low, high = offset  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"offset must be a pair (low, high), got {offset!r}") from None
    low, high = real(low, "offset low"), real(high, "offset high")
    if not 0 <= low <= high:
        raise ValueError(f"offset must have 0 <= low <= high, got ({low}, {high})")
    return low, high


def _runs_first(measurements: Measurements) -> NDArray[np.float64]:
    """The values with a runs axis in front, a copy."""
    return np.array(measurements.values, dtype=float).reshape(-1, len(measurements))


def _with_values(measurements: Measurements, values: NDArray[np.float64]) -> Measurements:
    shape = measurements.values.shape
    return Measurements(measurements.times, measurements.sensors, values.reshape(shape))


def _choose(
    measurements: Measurements,
    values: NDArray[np.float64],
    sensors: tuple[str, ...],
    fraction: float,
    streams: list[np.random.Generator],
) -> NDArray[np.bool_]:
    """Per run and per sensor, ``round(fraction * m)`` of its ``m`` present samples,
    uniformly without replacement: those that rank first in a random ordering of them,
    each run's drawn from its own stream."""
    keys = np.stack([stream.random(values.shape[1]) for stream in streams])
    keys[np.isnan(values)] = np.inf  # missing samples rank last and are never chosen
    chosen = np.zeros(values.shape, dtype=bool)
    for name in sensors:
        columns = np.flatnonzero(measurements.sensors == name)
        counts = np.rint(fraction * np.isfinite(keys[:, columns]).sum(axis=1)).astype(int)
        ranks = np.argsort(np.argsort(keys[:, columns], axis=1), axis=1)
        chosen[:, columns] = ranks < counts[:, None]
    return chosen
