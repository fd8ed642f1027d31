"""The CMU Plaza runs: a wheeled robot ranged to four radio beacons, with ground truth.

Djugash, Singh, Kantor and Zhang (ICRA 2006) drove a robot on a plaza among four ranging
radios at surveyed places. Two of their runs ship inside the ``gtsam`` package (BSD
licence) as ``gtsam/Data/Plaza1_.mat`` and ``Plaza2_.mat``; :func:`load` reads one from the
installed package (nothing is copied into this repository) into the book's terms:

* the odometry as the known input: the grid of odometry times and, on each interval, the
  speed and turn rate ``(v, omega)`` it reports (its increments over the interval divided
  by the interval's length), so that a noise held over an interval is the odometry's error;
* the ranges, one sensor per beacon (``"range_0"``, ... by the beacon's id), in time order;
* the beacons' surveyed positions;
* the ground truth ``(x, y, theta)`` on its own times.

The files hold, per run: ``DR`` (time s, distance increment m, heading increment rad), the
odometry; ``DRp`` (time, x, y, heading), a dead-reckoned path; ``TD`` (time, sender,
beacon id, range m); ``TL`` (beacon id, x, y); ``GT`` (time, x, y, heading). What was found
in them, with the numbers measured on this release (gtsam 4.3.0), and how each is handled,
is said where it is handled below.
"""

from __future__ import annotations

import importlib.resources
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import scipy.io
from numpy.typing import ArrayLike, NDArray

from agv import factor_graph
from agv._checks import positive
from agv.batch_means import mean_interval
from agv.filters.gaussian import wrap
from agv.filters.result import FilterResult
from agv.measurements import Measurements
from agv.scenario import InputProfile
from agv.unicycle import UnicycleRanges

#: The runs that ship with gtsam.
RUNS = ("Plaza1", "Plaza2")
#: The dataset's only sender id: one radio on the robot ranges to every beacon.
SENDER = 2

# Plaza2's ground-truth heading points backwards: along its own path the direction of
# motion (the course of successive ground-truth positions) minus the heading has a median
# of 3.08 rad, and 99.8 % of the moving steps differ by more than pi/2; on Plaza1 the same
# median is -0.016 rad. GTSAM's own Plaza2 example adds pi to the first heading too. The
# loader adds this offset to the ground truth's heading, then wraps it into [-pi, pi].
HEADING_OFFSET = MappingProxyType({"Plaza1": 0.0, "Plaza2": np.pi})


@dataclass(frozen=True, eq=False)
class PlazaRun:
    """One Plaza run in the book's terms; times in seconds from :attr:`start`.

    Attributes
    ----------
    name : str
        ``"Plaza1"`` or ``"Plaza2"``.
    start : float
        The dataset's clock at ``t = 0``, s: the first odometry time.
    grid : numpy.ndarray, shape (K + 1,)
        The odometry times, s: the edges of its K intervals.
    inputs : numpy.ndarray, shape (K, 2)
        Speed, m/s, and turn rate, rad/s, that the odometry reports over each interval.
    range_times : numpy.ndarray, shape (n,)
        Time of each range, s, non-decreasing.
    range_sensors : numpy.ndarray of str, shape (n,)
        Its sensor: ``"range_<beacon id>"``.
    range_values : numpy.ndarray, shape (n,)
        The range, m, as the radio reported it.
    beacons : mapping of str to (float, float)
        Each range sensor's beacon, surveyed position ``(x, y)``, m.
    truth_times : numpy.ndarray, shape (M,)
        Times of the ground truth, s.
    truth : numpy.ndarray, shape (M, 3)
        The ground truth ``(x, y, theta)``, m, m, rad, heading wrapped into [-pi, pi].
    """

    name: str
    start: float
    grid: NDArray[np.float64]
    inputs: NDArray[np.float64]
    range_times: NDArray[np.float64]
    range_sensors: NDArray[np.str_]
    range_values: NDArray[np.float64]
    beacons: MappingProxyType
    truth_times: NDArray[np.float64]
    truth: NDArray[np.float64]

    @property
    def duration(self) -> float:
        """Length of the odometry's record, s."""
        return float(self.grid[-1])

    @property
    def sensor_names(self) -> tuple[str, ...]:
        """The range sensors, in the order of :attr:`beacons`."""
        return tuple(self.beacons)

    def truth_at(self, times: NDArray[np.float64]) -> NDArray[np.float64]:
        """The ground truth interpolated linearly at ``times``, shape (len(times), 3); the
        heading is interpolated unwrapped and wrapped again."""
        times = np.asarray(times, dtype=float)
        heading = np.unwrap(self.truth[:, 2])
        columns = [np.interp(times, self.truth_times, self.truth[:, 0]),
                   np.interp(times, self.truth_times, self.truth[:, 1]),
                   wrap(np.interp(times, self.truth_times, heading))]  # fmt: skip
        return np.stack(columns, axis=-1)


#: Standard deviations of the start's error: position, m, and heading, rad. The filters
#: start at the ground truth's first pose with this uncertainty: a forklift leaves a dock
#: whose place it knows to about a metre, and its heading to a few degrees.
START_STD = (1.0, 0.1)
#: Consecutive blocks of :func:`summary`'s batch-means intervals (about 20 s of Plaza2).
SUMMARY_BLOCKS = 20
#: Prior standard deviations of the calibration states: a range scale (radio ranging is
#: off by a few per cent), a range bias, m, a turn-rate bias, rad/s, and a turn-rate scale.
CALIBRATION_STD = MappingProxyType(
    {"range scale": 0.05, "range bias": 3.0, "turn bias": 0.02, "turn scale": 0.05}
)


@dataclass(frozen=True)
class Noise:
    """The noise levels of the model: the ranges' and the odometry's.

    The odometry's errors are white noise densities on its speed and turn rate: held
    over an interval of ``h`` seconds their mean has the variance ``density / h``, so
    that the same densities serve the 5 Hz odometry of Plaza1 and the 10 Hz of Plaza2.

    Parameters
    ----------
    range_std : float
        Standard deviation of a range's noise, m.
    speed_density : float
        Of the speed's error, m^2/s.
    turn_density : float
        Of the turn rate's error, rad^2/s.
    """

    range_std: float
    speed_density: float
    turn_density: float

    def __post_init__(self) -> None:
        for name in ("range_std", "speed_density", "turn_density"):
            object.__setattr__(self, name, positive(getattr(self, name), name))

    def input_noise_cov(self, interval: float) -> NDArray[np.float64]:
        """The covariance of the inputs' error held over ``interval`` seconds."""
        return np.diag([self.speed_density, self.turn_density]) / positive(interval, "interval")


@dataclass(frozen=True)
class RangeSensor:
    """A beacon's range as the filters read it: its name and noise variance, m^2."""

    name: str
    variance: float


@dataclass(frozen=True, eq=False)
class PlazaScenario:
    """A Plaza run as the filters read a scenario (:class:`agv.filters.FilterScenario`).

    Attributes
    ----------
    name : str
    grid : numpy.ndarray, shape (K + 1,)
        The odometry times, s.
    inputs : InputProfile
        The odometry's speed and turn rate, changing at every odometry time.
    input_noise_cov : numpy.ndarray, shape (2, 2)
    sensors : tuple of RangeSensor
    P0 : numpy.ndarray, shape (n, n)
    """

    name: str
    grid: NDArray[np.float64]
    inputs: InputProfile
    input_noise_cov: NDArray[np.float64]
    sensors: tuple[RangeSensor, ...]
    P0: NDArray[np.float64]


def measurements(run: PlazaRun) -> Measurements:
    """The run's ranges as the filters read them, one sensor per beacon."""
    return Measurements(run.range_times, run.range_sensors, run.range_values)


def scenario(run: PlazaRun, system: UnicycleRanges, noise: Noise) -> PlazaScenario:
    """The filters' scenario of ``run`` under ``system`` with ``noise``.

    The input noise is held over each odometry interval with the covariance of
    :meth:`Noise.input_noise_cov` at the run's median interval; the initial covariance is
    :data:`START_STD` on the pose and :data:`CALIBRATION_STD` on the system's
    calibration states.
    """
    if tuple(system.beacons) != run.sensor_names:
        raise ValueError("system must have the run's beacons, in the run's order")
    interval = float(np.median(np.diff(run.grid)))
    values = np.vstack([run.inputs, run.inputs[-1:]])  # the last value holds from the end
    variances = [
        *np.square([START_STD[0], START_STD[0], START_STD[1]]),
        *(_calibration_std(name) ** 2 for name in system.state_names[3:]),
    ]
    return PlazaScenario(
        name=run.name,
        grid=run.grid,
        inputs=InputProfile(run.grid, values),
        input_noise_cov=noise.input_noise_cov(interval),
        sensors=tuple(RangeSensor(name, noise.range_std**2) for name in run.sensor_names),
        P0=np.diag(variances),
    )


def _calibration_std(state: str) -> float:
    return CALIBRATION_STD["range bias" if state.startswith("bias ") else state]


def initial_estimate(run: PlazaRun, system: UnicycleRanges) -> NDArray[np.float64]:
    """Where the filters start: the ground truth's pose at ``t = 0`` followed by the
    system's known calibration (the calibration states' prior means)."""
    return np.concatenate([run.truth_at(np.array([0.0]))[0], system.calibration_values()])


def dead_reckoning(run: PlazaRun, system: UnicycleRanges) -> NDArray[np.float64]:
    """The odometry integrated from :func:`initial_estimate` by the system's exact arcs,
    with nothing else: the path on the run's grid, shape (K + 1, n)."""
    path = [initial_estimate(run, system)[None]]
    for u, h in zip(run.inputs, np.diff(run.grid), strict=True):
        path.append(system.flow(path[-1], u[None], float(h)))
    return np.concatenate(path)


def pose_errors(run: PlazaRun, t: ArrayLike, x: ArrayLike) -> NDArray[np.float64]:
    """Estimated poses minus the ground truth at the same times, heading wrapped."""
    error = np.asarray(x, dtype=float)[..., :3] - run.truth_at(np.asarray(t, dtype=float))
    error[..., 2] = wrap(error[..., 2])
    return error


def position_rmse(run: PlazaRun, t: ArrayLike, x: ArrayLike) -> float:
    """Root-mean-square position error against the ground truth at the times ``t``, m."""
    error = pose_errors(run, t, x)
    return float(np.sqrt(np.mean(error[:, 0] ** 2 + error[:, 1] ** 2)))


def summary(run: PlazaRun, result: FilterResult) -> dict[str, float | tuple[float, float, float]]:
    """A filter's accuracy and consistency on ``run`` against its ground truth.

    Returns
    -------
    dict
        ``"rmse"`` and ``"largest"``, the position error's root mean square and maximum over
        the grid, m; ``"heading_rmse"``, rad; ``"nees"``, the mean position NEES over the
        grid divided by its 2 degrees of freedom, and ``"nis"``, the mean NIS per range
        over the events that used one, each as ``(mean, low, high)`` with the 95 %
        batch-means interval of :func:`agv.batch_means.mean_interval` over
        :data:`SUMMARY_BLOCKS` blocks (the terms of a run are autocorrelated);
        ``"rejected"``, the share of the ranges the filter's gate rejected, %.
    """
    error = pose_errors(run, result.t, result.x)
    distance = np.hypot(error[:, 0], error[:, 1])
    position = error[:, :2]
    nees = np.einsum("ki,kij,kj->k", position, np.linalg.inv(result.P[:, :2, :2]), position)
    events = result.events
    used = events.dof > 0
    return {
        "rmse": float(np.sqrt(np.mean(distance**2))),
        "heading_rmse": float(np.sqrt(np.mean(error[:, 2] ** 2))),
        "largest": float(distance.max()),
        "nees": mean_interval(nees / 2, SUMMARY_BLOCKS),
        "nis": mean_interval(events.nis[used] / events.dof[used], SUMMARY_BLOCKS),
        "rejected": float(100 * np.count_nonzero(events.rejected) / run.range_values.size),
    }


def batch_solution(
    run: PlazaRun, system: UnicycleRanges, noise: Noise, initial: ArrayLike
) -> factor_graph.BatchSolution:
    """GTSAM's batch solution of ``run`` under ``system`` (calibrations known) with
    ``noise``, started from the path ``initial`` (:func:`agv.factor_graph.batch_solution`
    with the filters' scenario: the same input noise, range variances and prior)."""
    fixed = scenario(run, system, noise)
    return factor_graph.batch_solution(
        system,
        run.grid,
        run.inputs,
        fixed.input_noise_cov,
        run.range_times,
        run.range_sensors,
        run.range_values,
        {sensor.name: sensor.variance for sensor in fixed.sensors},
        initial_estimate(run, system),
        fixed.P0,
        initial,
    )


def data_file(name: str):
    """The installed ``gtsam`` package's file of run ``name`` (a Traversable).

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`RUNS`.
    ModuleNotFoundError
        If ``gtsam`` is not installed, saying how to install it.
    """
    if name not in RUNS:
        raise ValueError(f"name must be one of {RUNS}, got {name!r}")
    try:
        files = importlib.resources.files("gtsam")
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            "the Plaza runs ship inside the 'gtsam' package, which is not installed: "
            "pip install gtsam (pinned in requirements.txt)",
            name="gtsam",
        ) from None
    return files / "Data" / f"{name}_.mat"


def load(name: str) -> PlazaRun:
    """Read the Plaza run ``name`` from the installed ``gtsam`` package.

    Parameters
    ----------
    name : {"Plaza1", "Plaza2"}

    Returns
    -------
    PlazaRun

    Raises
    ------
    ValueError
        If ``name`` is unknown, or the file is not what this loader was written for.
    ModuleNotFoundError
        If ``gtsam`` is not installed.
    """
    with data_file(name).open("rb") as handle:
        data = scipy.io.loadmat(handle)
    odometry, path, ranges, beacons, truth = (data[key] for key in ("DR", "DRp", "TD", "TL", "GT"))

    # The times are the robot's clock, s (3152 to 3562 on Plaza2, 3857 to 5790 on
    # Plaza1): t = 0 is put at the odometry's start, and `start` keeps the clock.
    # The odometry's k-th increment is over (DRp[k].t, DRp[k+1].t]: DRp holds one row
    # more than DR, at DR's times after a first one (DRp itself, a dead-reckoned path, is
    # not used: on Plaza1 it ends 33 m from the integral of DR's own increments, 42 m at
    # most, on Plaza2 within 6 cm of it). The intervals are 0.17 to 0.23 s on Plaza1
    # (5 Hz) and 0.008 to 0.35 s on Plaza2 (10 Hz). Increments over an interval become
    # rates over it.
    if not np.array_equal(path[1:, 0], odometry[:, 0]):
        raise ValueError(f"{name}: DRp's times after its first are not DR's")
    start = float(path[0, 0])
    grid = path[:, 0] - start
    interval = np.diff(grid)
    if np.any(interval <= 0):
        raise ValueError(f"{name}: the odometry's times do not increase")
    # The distance increment is never negative (the robot never reverses) and reads a
    # little above zero at rest (the smallest, 6.6e-5 m; on Plaza1 9.7 % of the
    # intervals move less than 1 mm): kept as it is.
    inputs = np.stack([odometry[:, 1] / interval, odometry[:, 2] / interval], axis=-1)

    # One sender (id 2: the robot's radio) and four beacons, ids 0, 1, 5 and 6. TL's
    # first column, labelled time in the dataset's description, is the beacon's id.
    if not np.all(ranges[:, 1] == SENDER):
        raise ValueError(f"{name}: TD has senders other than {SENDER}")
    ids = beacons[:, 0].astype(int)
    if not set(np.unique(ranges[:, 2]).astype(int)) <= set(ids):
        raise ValueError(f"{name}: TD ranges beacons that TL does not place")
    places = {
        f"range_{i}": (float(bx), float(by))
        for i, bx, by in zip(ids, *beacons[:, 1:].T, strict=True)
    }
    # Plaza1's ranges are not all in time order: two blocks (120 records at 5039.25 to
    # 5103.20 s, after records up to 5103.63 s, and 97 at 5438.27 to 5488.11 s, after
    # 5488.39 s) come late in the file. They repeat no record and their residuals against
    # the ground truth are like the others': they are sorted in (stably). Three pairs of
    # ranges share a time (two to one beacon with different values, 41.66 and 41.64 m,
    # 49.12 and 48.47 m): both are kept, as two samples of one instant. Plaza1's ranges
    # also stop for 96.8 s at 947 s and for 16 to 18 s twice; the filters predict through.
    order = np.argsort(ranges[:, 0], kind="stable")
    ranges = ranges[order]
    range_times = ranges[:, 0] - start
    # The ranges are biased, and the bias grows with the range: against the ground truth
    # a range reads 1.070 times the distance (per beacon 1.068 to 1.071 on both runs, with
    # an intercept within 0.11 m), with a residual of 0.54 to 0.56 m, white (lag-one
    # autocorrelation within 0.09) and no sample beyond 3.5 of its standard deviations.
    # The loader keeps the raw ranges: estimating the bias is the filters' job.
    range_sensors = np.array([f"range_{int(i)}" for i in ranges[:, 2]])

    # The ground truth has one row more than DR, its first 23 ms (Plaza1) or 11 ms
    # (Plaza2) before the odometry's start, then DR's times: it is kept on its own times,
    # the first one slightly negative. Its heading is kept within [-pi, pi] (Plaza1's runs
    # over [-pi/2, 3 pi/2]) after Plaza2's offset (HEADING_OFFSET). On Plaza1 the ground
    # truth's heading is the odometry's own (their increments agree to 1e-15 rad), so a
    # heading error on Plaza1 measures agreement with the odometry; on Plaza2 the
    # odometry's heading drifts from the ground truth's by -2.2 rad over the run
    # (d theta_truth = 1.015 d theta_odometry + 0.0070 rad/s dt).
    truth_times = truth[:, 0] - start
    pose = truth[:, 1:].copy()
    pose[:, 2] = wrap(pose[:, 2] + HEADING_OFFSET[name])

    return PlazaRun(
        name=name,
        start=start,
        grid=_frozen(grid),
        inputs=_frozen(inputs),
        range_times=_frozen(range_times),
        range_sensors=_frozen(range_sensors),
        range_values=_frozen(ranges[:, 3].copy()),
        beacons=MappingProxyType(dict(sorted(places.items()))),
        truth_times=_frozen(truth_times),
        truth=_frozen(pose),
    )


def _frozen(array: NDArray) -> NDArray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array
