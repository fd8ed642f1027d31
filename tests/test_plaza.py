"""The Plaza runs as the loader gives them, checked against the dataset's own evidence."""

import importlib.resources

import numpy as np
import pytest
import scipy.io

from agv import plaza
from agv.filters.gaussian import wrap
from agv.unicycle import UnicycleRanges


@pytest.fixture(scope="module", params=plaza.RUNS)
def run(request):
    return plaza.load(request.param)


def test_shapes_times_and_sensors(run):
    assert run.grid[0] == 0.0 and np.all(np.diff(run.grid) > 0)
    assert run.inputs.shape == (run.grid.size - 1, 2)
    assert np.all(np.diff(run.range_times) >= 0)
    assert run.range_times[0] >= 0 and run.range_times[-1] <= run.duration
    assert set(run.range_sensors) == set(run.beacons) and len(run.beacons) == 4
    assert run.truth.shape == (run.truth_times.size, 3)
    assert np.all(np.abs(run.truth[:, 2]) <= np.pi)
    assert 3000 < run.start < 6000  # the robot's clock, s


def test_the_inputs_integrate_to_the_dataset_s_own_dead_reckoning_on_plaza2():
    # DRp, the dataset's dead-reckoned path, is an independent integration of the same
    # increments (on Plaza2; on Plaza1 it is not, see the loader): the rates, the
    # intervals and their alignment must reproduce it.
    run = plaza.load("Plaza2")
    with plaza.data_file("Plaza2").open("rb") as handle:
        reference = scipy.io.loadmat(handle)["DRp"]
    path = plaza.dead_reckoning(run, UnicycleRanges(run.beacons))
    assert np.allclose(reference[:, 0] - run.start, run.grid)
    assert np.max(np.hypot(*(path[:, :2] - reference[:, 1:3]).T)) < 0.1


def test_the_heading_points_along_the_motion(run):
    # Plaza2's ground truth needed pi added: the loader's offset must make its heading
    # agree with the direction in which its own positions move.
    step = np.diff(run.truth[:, :2], axis=0)
    moving = np.hypot(*step.T) > 0.05
    course = np.arctan2(step[:, 1], step[:, 0])
    assert np.median(np.abs(wrap(course - run.truth[:-1, 2]))[moving]) < 0.05


def test_each_range_belongs_to_its_beacon(run):
    # With the beacons swapped the ranges would not follow the distances: against the
    # ground truth each beacon's ranges are a line in the distance with a residual of a
    # fraction of a metre (a mismatched beacon leaves tens of metres).
    for name, place in run.beacons.items():
        chosen = run.range_sensors == name
        where = run.truth_at(run.range_times[chosen])
        distance = np.hypot(where[:, 0] - place[0], where[:, 1] - place[1])
        design = np.c_[distance, np.ones_like(distance)]
        coefficients, *_ = np.linalg.lstsq(design, run.range_values[chosen], rcond=None)
        residual = run.range_values[chosen] - design @ coefficients
        assert residual.std() < 0.7


def test_truth_at_interpolates_the_heading_across_the_wrap():
    run = plaza.load("Plaza1")
    jumps = np.flatnonzero(np.abs(np.diff(run.truth[:, 2])) > np.pi)
    k = jumps[0]
    middle = run.truth_at(np.array([(run.truth_times[k] + run.truth_times[k + 1]) / 2]))[0, 2]
    ends = run.truth[k : k + 2, 2]
    assert abs(wrap(middle - ends[0])) < abs(wrap(ends[1] - ends[0]))
    assert np.allclose(run.truth_at(run.truth_times[5:8]), run.truth[5:8])


def test_without_gtsam_the_error_names_it(monkeypatch):
    def missing(name):
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)

    monkeypatch.setattr(importlib.resources, "files", missing)
    with pytest.raises(ModuleNotFoundError, match="gtsam"):
        plaza.load("Plaza1")


def test_an_unknown_run_is_refused():
    with pytest.raises(ValueError, match="Plaza1"):
        plaza.load("Plaza3")
