"""agv.faults: each fault changes what it says and only that; bad arguments are named."""

import numpy as np
import pytest

from agv import faults
from agv.measurements import Measurements


def _stream(runs=None):
    """Two seconds of the four sensors, with a few samples already missing."""
    samples = {
        "phi_dot": (np.arange(0, 2.0001, 0.1), None),
        "psi": (np.round(np.arange(0, 2.0001, 0.08), 12), None),
        "x": (np.round(np.arange(0, 2.0001, 0.05), 12), None),
        "d_a": (np.round(np.arange(0, 2.0001, 0.05), 12), None),
    }
    rng = np.random.default_rng(0)
    stream = Measurements.from_samples(
        {name: (t, rng.normal(size=t.size)) for name, (t, _) in samples.items()}
    )
    values = np.array(stream.values)
    values[[3, 17]] = np.nan
    if runs is not None:
        values = np.stack([values + run for run in range(runs)])
    return Measurements(stream.times, stream.sensors, values)


def _present(stream, sensor):
    return np.sum(~np.isnan(stream.values[..., stream.sensors == sensor]), axis=-1)


@pytest.mark.parametrize("runs", [None, 4])
def test_outliers_move_the_chosen_share_of_the_named_sensors_by_the_offset(runs):
    clean = _stream(runs)
    spoiled = faults.outliers(
        clean, np.random.default_rng(1), sensors=("x", "d_a"), fraction=0.1, offset=(2.0, 3.0)
    )
    np.testing.assert_array_equal(spoiled.times, clean.times)
    np.testing.assert_array_equal(spoiled.sensors, clean.sensors)
    moved = faults.changed(clean, spoiled)
    for sensor in ("x", "d_a"):
        column = clean.sensors == sensor
        expected = np.rint(0.1 * _present(clean, sensor))
        np.testing.assert_array_equal(moved[..., column].sum(axis=-1), expected)
    assert not moved[..., np.isin(clean.sensors, ["phi_dot", "psi"])].any()
    size = np.abs(spoiled.values - clean.values)[moved]
    assert size.size and np.all((size >= 2.0) & (size <= 3.0))
    # Missing samples stay missing and are never chosen.
    np.testing.assert_array_equal(np.isnan(spoiled.values), np.isnan(clean.values))


def test_the_same_generator_state_spoils_the_same_samples_and_runs_differ():
    clean = _stream(runs=3)
    first = faults.outliers(clean, np.random.default_rng(5), sensors=("x",), fraction=0.2)
    again = faults.outliers(clean, np.random.default_rng(5), sensors=("x",), fraction=0.2)
    np.testing.assert_array_equal(first.values, again.values)
    moved = faults.changed(clean, first)
    assert not np.array_equal(moved[0], moved[1])


@pytest.mark.parametrize("fault", ["outliers", "dropouts"])
def test_run_i_is_spoiled_alike_in_a_batch_of_40_and_in_one_of_200(fault):
    """Each run draws from its own stream: run i of 40 is run i of 200, bit for bit; a
    single run is run 0; the streams of runs 150 to 159 alone spoil them as in the batch."""

    def spoil(stream, rng):
        if fault == "outliers":
            return faults.outliers(stream, rng, sensors=("x", "d_a"), fraction=0.1)
        return faults.dropouts(stream, rng, fraction=0.25)

    small, large = _stream(runs=40), _stream(runs=200)
    few = spoil(small, np.random.default_rng(7)).values
    many = spoil(large, np.random.default_rng(7)).values
    np.testing.assert_array_equal(few, many[:40])
    assert not np.array_equal(
        faults.changed(small, spoil(small, np.random.default_rng(8)))[0],
        faults.changed(small, spoil(small, np.random.default_rng(7)))[0],
    )
    one = spoil(Measurements(small.times, small.sensors, small.values[0]), np.random.default_rng(7))
    np.testing.assert_array_equal(one.values, few[0])
    chosen = range(150, 160)
    streams = [np.random.default_rng(np.random.SeedSequence(7, spawn_key=(i,))) for i in chosen]
    part = Measurements(large.times, large.sensors, large.values[150:160])
    np.testing.assert_array_equal(spoil(part, streams).values, many[150:160])


@pytest.mark.parametrize("runs", [None, 3])
def test_dropouts_make_the_chosen_share_of_each_sensor_missing(runs):
    clean = _stream(runs)
    spoiled = faults.dropouts(clean, np.random.default_rng(2), fraction=0.25)
    lost = faults.changed(clean, spoiled)
    assert np.all(np.isnan(spoiled.values[lost]))
    np.testing.assert_array_equal(spoiled.values[~lost], clean.values[~lost])
    for sensor in clean.sensor_names:
        column = clean.sensors == sensor
        np.testing.assert_array_equal(
            lost[..., column].sum(axis=-1), np.rint(0.25 * _present(clean, sensor))
        )
    only_psi = faults.dropouts(clean, np.random.default_rng(2), fraction=1.0, sensors=["psi"])
    lost = faults.changed(clean, only_psi)
    assert np.all(np.isnan(only_psi.values[..., clean.sensors == "psi"]))
    assert not lost[..., clean.sensors != "psi"].any()


def test_an_outage_silences_the_named_sensors_over_the_window_only():
    clean = _stream(runs=2)
    spoiled = faults.outage(clean, sensors=("x", "d_a"), start=0.5, end=1.0)
    lost = faults.changed(clean, spoiled)
    window = (clean.times >= 0.5) & (clean.times < 1.0)
    lidar = np.isin(clean.sensors, ["x", "d_a"])
    assert np.all(np.isnan(spoiled.values[:, window & lidar]))
    assert not lost[:, ~(window & lidar)].any()
    # Every run loses the same samples: those that were present in the window.
    np.testing.assert_array_equal(lost[0], window & lidar & ~np.isnan(clean.values[0]))
    np.testing.assert_array_equal(lost[0], lost[1])


def test_changed_takes_two_missing_samples_as_equal():
    clean = _stream()
    assert not faults.changed(clean, clean).any()
    with pytest.raises(ValueError, match="before and after"):
        faults.changed(clean, _stream(runs=2))


@pytest.mark.parametrize(
    ("call", "error", "name"),
    [
        (lambda s, g: faults.outliers(s, g, sensors=("y",), fraction=0.1), ValueError, "sensors"),
        (lambda s, g: faults.outliers(s, g, sensors="x", fraction=0.1), ValueError, "sensors"),
        (lambda s, g: faults.outliers(s, g, sensors=(), fraction=0.1), ValueError, "sensors"),
        (lambda s, g: faults.outliers(s, g, sensors=("x",), fraction=1.5), ValueError, "fraction"),
        (
            lambda s, g: faults.outliers(s, g, sensors=("x",), fraction=np.nan),
            ValueError,
            "fraction",
        ),
        (
            lambda s, g: faults.outliers(s, g, sensors=("x",), fraction=0.1, offset=(3.0, 1.0)),
            ValueError,
            "offset",
        ),
        (
            lambda s, g: faults.outliers(s, g, sensors=("x",), fraction=0.1, offset=(-1.0, 1.0)),
            ValueError,
            "offset",
        ),
        (
            lambda s, g: faults.outliers(s, g, sensors=("x",), fraction=0.1, offset=2.0),
            ValueError,
            "offset",
        ),
        (lambda s, g: faults.outliers(s, 3, sensors=("x",), fraction=0.1), TypeError, "rng"),
        (lambda s, g: faults.outliers(s, [3], sensors=("x",), fraction=0.1), TypeError, "rng"),
        (lambda s, g: faults.dropouts(s, [g, g], fraction=0.1), ValueError, "rng"),
        (lambda s, g: faults.dropouts(s, 0, fraction=0.1), TypeError, "rng"),
        (lambda s, g: faults.dropouts(s.values, g, fraction=0.1), TypeError, "measurements"),
        (lambda s, g: faults.dropouts(s, g, fraction=-0.1), ValueError, "fraction"),
        (lambda s, g: faults.outage(s, sensors=("x",), start=1.0, end=1.0), ValueError, "start"),
        (lambda s, g: faults.outage(s, sensors=("x",), start=0.0, end=np.inf), ValueError, "end"),
        (lambda s, g: faults.outage(s, sensors=["gps"], start=0.0, end=1.0), ValueError, "sensors"),
    ],
)
def test_bad_arguments_are_named(call, error, name):
    with pytest.raises(error, match=name):
        call(_stream(), np.random.default_rng(0))
