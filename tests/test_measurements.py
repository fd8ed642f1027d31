"""Tests of agv.measurements.Measurements."""

import numpy as np
import pytest

from agv.measurements import Measurements


def _stream():
    return Measurements(
        times=[0.0, 0.0, 0.05, 0.08, 0.1, 0.1, 0.1],
        sensors=["x", "d_a", "x", "psi", "phi_dot", "x", "d_a"],
        values=[1.0, 2.0, 3.0, np.nan, 5.0, 6.0, 7.0],
    )


def test_length_and_read_only_arrays():
    stream = _stream()
    assert len(stream) == 7
    for array in (stream.times, stream.sensors, stream.values):
        assert not array.flags.writeable


def test_sensor_names_in_canonical_order():
    assert _stream().sensor_names == ("phi_dot", "psi", "x", "d_a")


def test_of_selects_one_sensor():
    times, values = _stream().of("x")
    np.testing.assert_array_equal(times, [0.0, 0.05, 0.1])
    np.testing.assert_array_equal(values, [1.0, 3.0, 6.0])
    times, values = _stream().of("psi")
    np.testing.assert_array_equal(times, [0.08])
    assert np.isnan(values[0])  # the missing sample keeps its place
    with pytest.raises(ValueError, match="sensor"):
        _stream().of("y")


def test_groups_by_exact_time():
    groups = list(_stream().groups())
    assert [g[0] for g in groups] == [0.0, 0.05, 0.08, 0.1]
    assert [g[1] for g in groups] == [("x", "d_a"), ("x",), ("psi",), ("phi_dot", "x", "d_a")]
    np.testing.assert_array_equal(groups[3][2], [5.0, 6.0, 7.0])
    assert np.isnan(groups[2][2][0])
    assert sum(len(g[1]) for g in groups) == len(_stream())


def test_empty_stream_has_no_groups():
    stream = Measurements([], [], [])
    assert len(stream) == 0
    assert list(stream.groups()) == []
    assert stream.sensor_names == ()


@pytest.mark.parametrize(
    ("times", "sensors", "values", "field"),
    [
        ([0.1, 0.0], ["x", "x"], [1.0, 2.0], "times"),
        ([0.0, np.nan], ["x", "x"], [1.0, 2.0], "times"),
        ([0.0, 0.1], ["x"], [1.0, 2.0], "same length"),
        ([[0.0, 0.1]], [["x", "x"]], [[1.0, 2.0]], "times"),
        ([0.0, 0.1], ["x", ""], [1.0, 2.0], "sensors"),
        ([0.0, 0.1], ["x", "x"], [1.0, np.inf], "values"),
    ],
)
def test_rejects_bad_input(times, sensors, values, field):
    with pytest.raises(ValueError, match=field):
        Measurements(times, sensors, values)


def test_from_samples_merges_and_orders_ties_canonically():
    stream = Measurements.from_samples(
        {
            "d_a": ([0.0, 0.05, 0.1], [10.0, 11.0, 12.0]),
            "x": ([0.0, 0.05, 0.1], [20.0, 21.0, 22.0]),
            "psi": ([0.0, 0.08], [30.0, 31.0]),
            "phi_dot": ([0.0, 0.1], [40.0, 41.0]),
        }
    )
    np.testing.assert_array_equal(stream.times, [0, 0, 0, 0, 0.05, 0.05, 0.08, 0.1, 0.1, 0.1])
    assert stream.sensors.tolist() == [
        "phi_dot", "psi", "x", "d_a", "x", "d_a", "psi", "phi_dot", "x", "d_a",
    ]  # fmt: skip
    np.testing.assert_array_equal(stream.values, [40, 30, 20, 10, 21, 11, 31, 41, 22, 12])


def test_from_samples_sorts_a_shuffled_series_and_round_trips():
    stream = Measurements.from_samples({"x": ([0.2, 0.0, 0.1], [3.0, 1.0, 2.0])})
    np.testing.assert_array_equal(stream.times, [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(stream.of("x")[1], [1.0, 2.0, 3.0])


def test_from_samples_rejects_unnamed_sensor_and_ragged_series():
    with pytest.raises(ValueError, match="samples"):
        Measurements.from_samples({"": ([0.0], [1.0])})
    with pytest.raises(ValueError, match="samples"):
        Measurements.from_samples({"x": ([0.0, 0.1], [1.0])})


def test_other_models_sensors_are_kept_after_the_agvs_in_their_own_order():
    """Any non-empty name is a sensor (a beacon's range, say); whether a scenario has it is
    the filters' check (tests/test_bad_input.py)."""
    stream = Measurements.from_samples(
        {
            "beacon_12": ([0.0, 0.2], [5.0, 6.0]),
            "x": ([0.0], [1.0]),
            "beacon_3": ([0.0, 0.1], [7.0, 8.0]),
        }
    )
    assert stream.sensors.tolist() == ["x", "beacon_12", "beacon_3", "beacon_3", "beacon_12"]
    assert stream.sensor_names == ("x", "beacon_12", "beacon_3")
    np.testing.assert_array_equal(stream.of("beacon_12")[1], [5.0, 6.0])


def _batch():
    single = _stream()
    second = Measurements(single.times, single.sensors, single.values * 10)
    return Measurements.stack([single, second])


def test_a_batch_keeps_its_runs_axis_in_front():
    batch = _batch()
    assert batch.runs == 2 and _stream().runs is None
    assert len(batch) == 7
    times, values = batch.of("x")
    np.testing.assert_array_equal(times, [0.0, 0.05, 0.1])
    np.testing.assert_array_equal(values, [[1.0, 3.0, 6.0], [10.0, 30.0, 60.0]])
    last = list(batch.groups())[-1]
    assert last[1] == ("phi_dot", "x", "d_a")
    np.testing.assert_array_equal(last[2], [[5.0, 6.0, 7.0], [50.0, 60.0, 70.0]])
    np.testing.assert_array_equal(batch.run(1).values, _stream().values * 10)


def test_stack_refuses_runs_that_do_not_share_times():
    other = Measurements([0.0], ["x"], [1.0])
    with pytest.raises(ValueError, match=r"runs\[1\]"):
        Measurements.stack([_stream(), other])
    with pytest.raises(ValueError, match="empty"):
        Measurements.stack([])
    with pytest.raises(ValueError, match="single run"):
        Measurements.stack([_batch()])
    with pytest.raises(ValueError, match="batch"):
        _stream().run(0)


def test_values_with_three_axes_are_refused():
    with pytest.raises(ValueError, match="values"):
        Measurements([0.0], ["x"], np.zeros((1, 1, 1)))
