"""When a filter predicts and when it updates: the events of one scenario's measurements.

The truth holds the input noise ``w_k`` constant over each grid step ``[t_k, t_(k+1))``
of the scenario (0.05 s), and the nominal torques change at the input profile's own edges
(the steering pulse starts at 0.58 s). The filters walk a list of *events*:

* every grid time ``t_k`` is an event: the noise of the step that starts there, ``w_k``,
  enters the filter's state as a fresh ``N(0, Q)`` variable (and the previous step's noise,
  which nothing later depends on, leaves it);
* with ``timing="exact"`` every sample time inside a step is an event too, at which the
  joint distribution of the state and that step's noise is updated; the prediction from
  one event to the next is cut at the input profile's edges, each piece with its own
  nominal torque;
* with ``timing="tick"``, the report's scheme, the events are the grid times only, each
  sample is used at the first grid time at or after its own time, and the nominal torque of
  a step is the profile's value at the step's start (``Run.u_nominal``).

Samples that share an event form one stacked update.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from agv.filters.system import FilterScenario
from agv.measurements import Measurements
from agv.scenario import TIME_TOLERANCE

Timing = Literal["exact", "tick"]
TIMINGS = ("exact", "tick")


@dataclass(frozen=True, eq=False)
class Event:
    """One event of a :class:`Timeline`.

    Attributes
    ----------
    time : float
        When, s.
    fresh_noise : bool
        Whether it is a grid time, where a new step's input noise enters.
    pieces : tuple of (float, numpy.ndarray)
        The prediction from the previous event: durations, s, and nominal inputs (m,)
        (the AGV's torques, N m) of the pieces into which the input profile's edges cut
        it; empty for the first.
    records : numpy.ndarray of int
        Indices into the measurement stream of the samples used here.
    sensors : tuple of str
        Their sensors.
    variances : numpy.ndarray
        Their noise variances, from the scenario's sensors.
    """

    time: float
    fresh_noise: bool
    pieces: tuple[tuple[float, NDArray[np.float64]], ...]
    records: NDArray[np.int64]
    sensors: tuple[str, ...]
    variances: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Timeline:
    """The events of a filter run, in time order.

    Attributes
    ----------
    timing : {"exact", "tick"}
    events : tuple of Event
    grid_events : numpy.ndarray of int, shape (K + 1,)
        Index of the event at each grid time of the scenario.
    records : numpy.ndarray of int, shape (J, w)
        The records of each event's samples (as ``Event.records``), padded with -1 to the
        largest number ``w`` of samples of one event.
    sensors : numpy.ndarray of str, shape (J, w)
        Their sensors, padded with ``""``.
    """

    timing: Timing
    events: tuple[Event, ...]
    grid_events: NDArray[np.int64]
    records: NDArray[np.int64]
    sensors: NDArray[np.str_]

    @property
    def times(self) -> NDArray[np.float64]:
        """Event times, s."""
        return np.array([event.time for event in self.events])

    @property
    def fresh_noise(self) -> NDArray[np.bool_]:
        """Which events are grid times."""
        return np.array([event.fresh_noise for event in self.events])

    @property
    def max_records(self) -> int:
        """The largest number of samples of one event."""
        return self.records.shape[1]

    def input_edges(self) -> NDArray[np.float64]:
        """Where the nominal input the filter predicts with changes, s.

        Walks the prediction pieces of every event: an edge is the start of a piece whose
        nominal input differs from the previous piece's. With exact timing these are the
        input profile's own edges; with tick timing the first grid time at or after each.
        """
        edges = []
        previous = None
        start = self.events[0].time if self.events else 0.0
        for event in self.events:
            for duration, nominal in event.pieces:
                if previous is not None and not np.array_equal(nominal, previous):
                    edges.append(start)
                previous = nominal
                start += duration
            start = event.time  # no drift from the sum of the durations
        return np.array(edges)


def build_timeline(
    scenario: FilterScenario, measurements: Measurements, timing: Timing
) -> Timeline:
    """The events at which a filter of ``scenario`` processes ``measurements``.

    Parameters
    ----------
    scenario : FilterScenario
        Gives the grid, the input profile and the sensors' variances
        (:class:`agv.scenario.Scenario`, or another model's).
    measurements : Measurements
        The samples (one run or a batch; only the times and sensors matter here).
    timing : {"exact", "tick"}
        See the module's docstring.

    Returns
    -------
    Timeline

    Raises
    ------
    ValueError
        If ``timing`` is unknown, a sample comes from a sensor the scenario does not have,
        or a sample time lies outside the scenario's ``[0, duration]``.
    """
    if timing not in TIMINGS:
        raise ValueError(f"timing must be one of {TIMINGS}, got {timing!r}")
    grid = scenario.grid
    times = _snapped_sample_times(measurements.times, grid)
    variance = {sensor.name: sensor.variance for sensor in scenario.sensors}
    unknown = sorted(set(measurements.sensors.tolist()) - set(variance))
    if unknown:
        raise ValueError(
            f"measurements: sensors {unknown} are not in the scenario {scenario.name!r}"
        )
    if timing == "tick":
        event_times = grid
        # Each sample goes to the first grid time at or after it.
        assigned = np.searchsorted(grid, times, side="left")
    else:
        event_times = np.union1d(grid, times)
        assigned = np.searchsorted(event_times, times, side="left")
    is_grid = np.isin(event_times, grid)
    pieces = _pieces(scenario, event_times, timing)
    # The records of each event: 'assigned' is sorted, so each event's are one slice.
    bounds = np.searchsorted(assigned, np.arange(event_times.size + 1))
    events = []
    for j, time in enumerate(event_times):
        records = np.arange(bounds[j], bounds[j + 1])
        sensors = tuple(measurements.sensors[records].tolist())
        events.append(
            Event(
                time=float(time),
                fresh_noise=bool(is_grid[j]),
                pieces=pieces[j],
                records=records,
                sensors=sensors,
                variances=np.array([variance[name] for name in sensors]),
            )
        )
    # The same records padded into one array: event j's are bounds[j] + 0, 1, ...
    counts = np.diff(bounds)
    slot = np.arange(counts.max(initial=0))
    present = slot < counts[:, None]
    records = np.where(present, bounds[:-1, None] + slot, -1)
    sensors = np.where(present, measurements.sensors[np.where(present, records, 0)], "")
    return Timeline(timing, tuple(events), np.flatnonzero(is_grid), records, sensors)


def _snapped_sample_times(times: NDArray[np.float64], grid: NDArray[np.float64]) -> NDArray:
    """Sample times, with those within TIME_TOLERANCE of a grid time moved onto it."""
    if times.size and (times[0] < -TIME_TOLERANCE or times[-1] > grid[-1] + TIME_TOLERANCE):
        raise ValueError(
            f"measurements: sample times must lie in the scenario's [0, {grid[-1]}] s, got "
            f"[{times[0]}, {times[-1]}]"
        )
    nearest = np.clip(np.searchsorted(grid, times), 1, grid.size - 1)
    nearest = np.where(
        np.abs(grid[nearest - 1] - times) <= np.abs(grid[nearest] - times), nearest - 1, nearest
    )
    close = np.abs(grid[nearest] - times) <= TIME_TOLERANCE
    return np.where(close, grid[nearest], times)


def _pieces(
    scenario: FilterScenario, event_times: NDArray[np.float64], timing: Timing
) -> list[tuple[tuple[float, NDArray[np.float64]], ...]]:
    """The prediction into each event, cut at the input edges inside it (none into the
    first event)."""
    starts, ends = event_times[:-1], event_times[1:]
    nominal = scenario.inputs(starts)
    edges = scenario.inputs.breakpoints
    pieces: list[tuple[tuple[float, NDArray[np.float64]], ...]] = [()]
    for start, end, value in zip(starts, ends, nominal, strict=True):
        inside = edges[(edges > start) & (edges < end)] if timing == "exact" else ()
        if not len(inside):
            pieces.append(((float(end - start), value),))
            continue
        cuts = [start, *inside, end]
        pieces.append(
            tuple((float(b - a), scenario.inputs(a)) for a, b in itertools.pairwise(cuts))
        )
    return pieces
