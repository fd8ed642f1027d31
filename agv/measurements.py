"""A time-ordered stream of sensor samples, as the filters consume it.

Each record is ``(time, sensor, value)``. Records are sorted by time; records at the same
instant form a group, which a filter processes as one stacked measurement. A ``NaN`` value
is a missing sample (a dropped packet, a sensor outage): it keeps its place in the stream so
that the timing stays visible, and the filters skip it on purpose.

Equal instants are recognised by exact float equality, so the times of different sensors
must be built the same way; :func:`agv.scenario.multiples` does that.

The sensors are named by any non-empty strings: the AGV's (:data:`agv.model.SENSOR_NAMES`)
or another model's. Whether a name is one a scenario has is checked where the samples are
used, by the filters' timeline (:func:`agv.filters.build_timeline`); the AGV's names come
first, in their order, wherever the stream orders its sensors.

A batch
-------
Many runs of one scenario share their sample times and sensors and differ only in the
values. A batch is one :class:`Measurements` whose ``values`` have a leading runs axis,
shape ``(runs, n)``; every method then keeps that axis in front. The filters take a batch
as they take one run, and return results with the same leading axis.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agv.model import SENSOR_NAMES


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Measurements:
    """Sensor samples ``(times[i], sensors[i], values[i])`` in non-decreasing time order.

    Parameters
    ----------
    times : array_like, shape (n,)
        Sample times, s; finite and non-decreasing.
    sensors : array_like of str, shape (n,)
        Which sensor each sample comes from: non-empty names (for the AGV, from
        :data:`agv.model.SENSOR_NAMES`).
    values : array_like, shape (n,) or (runs, n)
        Sampled values; ``NaN`` marks a missing sample, which the filters skip. A leading
        axis makes a batch of runs that share the times and sensors.

    Raises
    ------
    ValueError
        If ``times`` and ``sensors`` are not 1-D of one length, ``values`` does not end in
        that length (or has more than two axes), a time is not finite, the times
        decrease, a sensor name is empty, or a value is infinite.
    """

    times: NDArray[np.float64]
    sensors: NDArray[np.str_]
    values: NDArray[np.float64]

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        sensors = np.array(self.sensors, dtype=str)
        values = np.array(self.values, dtype=float)
        for name, array in (("times", times), ("sensors", sensors)):
            if array.ndim != 1:
                raise ValueError(f"{name} must be 1-D, got shape {array.shape}")
        if values.ndim not in (1, 2):
            raise ValueError(f"values must have shape (n,) or (runs, n), got {values.shape}")
        if not times.size == sensors.size == values.shape[-1]:
            raise ValueError(
                "times, sensors and values must have the same length, got "
                f"{times.size}, {sensors.size}, {values.shape[-1]}"
            )
        if not np.all(np.isfinite(times)):
            raise ValueError("times must be finite")
        if np.any(np.diff(times) < 0):
            raise ValueError("times must be sorted (non-decreasing)")
        if sensors.size and np.any(np.char.str_len(sensors) == 0):
            raise ValueError("sensors must be non-empty names")
        if np.any(np.isinf(values)):
            raise ValueError("values must be finite or NaN (missing)")
        object.__setattr__(self, "times", _frozen(times))
        object.__setattr__(self, "sensors", _frozen(sensors))
        object.__setattr__(self, "values", _frozen(values))

    @classmethod
    def from_samples(cls, samples: Mapping[str, tuple[ArrayLike, ArrayLike]]) -> Measurements:
        """Merge per-sensor sample series into one time-ordered stream.

        Parameters
        ----------
        samples : mapping of str to (times, values)
            For each sensor its sample times and values, 1-D arrays of one length; the
            times of one sensor need not be sorted.

        Returns
        -------
        Measurements
            Sorted by time; records at the same time are ordered by sensor, the AGV's in the
            order of :data:`agv.model.SENSOR_NAMES`, then any other in the order of
            ``samples``; each sensor's own order is kept.
        """
        names = _ordered(samples)
        times, sensors, values = [], [], []
        for name in names:
            t, v = (np.atleast_1d(np.asarray(a, dtype=float)) for a in samples[name])
            if t.shape != v.shape or t.ndim != 1:
                raise ValueError(f"samples[{name!r}] must be two 1-D arrays of one length")
            times.append(t)
            values.append(v)
            sensors.append(np.full(t.size, name, dtype=object))
        if not names:
            return cls(np.empty(0), np.empty(0, dtype=str), np.empty(0))
        times_all = np.concatenate(times)
        order = np.argsort(times_all, kind="stable")
        return cls(
            times_all[order],
            np.concatenate(sensors)[order].astype(str),
            np.concatenate(values)[order],
        )

    @classmethod
    def stack(cls, runs: Sequence[Measurements]) -> Measurements:
        """A batch from single runs that share their times and sensors.

        Raises
        ------
        ValueError
            If ``runs`` is empty, holds a batch, or the runs' times or sensors differ.
        """
        runs = list(runs)
        if not runs:
            raise ValueError("runs must not be empty")
        first = runs[0]
        for index, run in enumerate(runs):
            if not isinstance(run, Measurements) or run.runs is not None:
                raise ValueError(f"runs[{index}] must be the Measurements of a single run")
            if not (
                np.array_equal(run.times, first.times)
                and np.array_equal(run.sensors, first.sensors)
            ):
                raise ValueError(f"runs[{index}] has other sample times or sensors than runs[0]")
        return cls(first.times, first.sensors, np.stack([run.values for run in runs]))

    def __len__(self) -> int:
        return int(self.times.size)

    @property
    def runs(self) -> int | None:
        """Number of runs in a batch, or ``None`` for a single run."""
        return None if self.values.ndim == 1 else int(self.values.shape[0])

    def run(self, index: int) -> Measurements:
        """One run of a batch, as the Measurements of a single run."""
        if self.runs is None:
            raise ValueError("run() needs a batch; these are the measurements of one run")
        return Measurements(self.times, self.sensors, self.values[index])

    @property
    def sensor_names(self) -> tuple[str, ...]:
        """The sensors present: the AGV's in the order of :data:`agv.model.SENSOR_NAMES`,
        then any other in the order of its first sample."""
        return _ordered(dict.fromkeys(self.sensors.tolist()))

    def of(self, sensor: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Times and values of one sensor's samples.

        The values keep a batch's leading runs axis.

        Raises
        ------
        ValueError
            If the stream has no sample of ``sensor``.
        """
        mask = self.sensors == sensor
        if not mask.any():
            raise ValueError(
                f"sensor {sensor!r} has no samples here; the stream has {self.sensor_names}"
            )
        return _frozen(self.times[mask]), _frozen(self.values[..., mask])

    def groups(self) -> Iterator[tuple[float, tuple[str, ...], NDArray[np.float64]]]:
        """The records grouped by equal time, in time order.

        Yields
        ------
        time : float
            The common sample time, s.
        sensors : tuple of str
            The sensors sampled at that time, in stream order.
        values : numpy.ndarray
            Their values, shape (len(sensors),), or (runs, len(sensors)) for a batch; NaN
            for a missing sample.
        """
        if not len(self):
            return
        starts = np.flatnonzero(np.r_[True, self.times[1:] != self.times[:-1]])
        ends = np.r_[starts[1:], len(self)]
        for start, end in zip(starts, ends, strict=True):
            yield (
                float(self.times[start]),
                tuple(self.sensors[start:end].tolist()),
                _frozen(self.values[..., start:end].copy()),
            )

    def unique_times(self) -> NDArray[np.float64]:
        """The distinct sample times, sorted, s."""
        return _frozen(np.unique(self.times))


def _ordered(names: Iterable[str]) -> tuple[str, ...]:
    """``names`` with the AGV's first, in their order, then the others as they come.

    Raises
    ------
    ValueError
        If a name is not a non-empty string.
    """
    names = list(names)
    for name in names:
        if not isinstance(name, str) or not name:
            raise ValueError(f"samples keys must be non-empty sensor names, got {name!r}")
    ours = [name for name in SENSOR_NAMES if name in names]
    return (*ours, *(name for name in names if name not in SENSOR_NAMES))
