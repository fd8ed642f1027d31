"""Tests of agv.export: .mat and .npz round trips, bit for bit, and the MATLAB layout."""

from dataclasses import dataclass, fields, replace

import numpy as np
import pytest
import scipy.io

from agv import export
from agv.filters import ekf, rts, ukf
from agv.measurements import Measurements
from agv.params import VehicleParams
from agv.scenario import case_study
from agv.simulation import simulate, simulate_batch, simulate_many

SUFFIXES = (".mat", ".npz")


def _short_case(duration=1.0):
    return replace(case_study(), duration=duration, params=VehicleParams(mp=18.0))


@pytest.fixture(scope="module")
def batch():
    """Three runs spawned from a SeedSequence, with a vehicle that is not the default."""
    return simulate_many(_short_case(), 3, np.random.SeedSequence(21), progress=False)


@pytest.fixture(scope="module")
def run_with_gaps(batch):
    """Run 1 of the batch with two of its samples missing (NaN)."""
    run = batch.run(1)
    values = np.array(run.measurements.values)
    values[[3, 10]] = np.nan
    stream = run.measurements
    return replace(run, measurements=Measurements(stream.times, stream.sensors, values))


def _assert_same_bits(a, b, where):
    assert isinstance(b, np.ndarray), where
    assert (a.dtype, a.shape) == (b.dtype, b.shape), where
    assert a.tobytes() == b.tobytes(), where


def _assert_same(a, b, where="result"):
    """Field by field: arrays bit for bit, nested dataclasses recursively, the rest ==."""
    assert type(a) is type(b), where
    if isinstance(a, np.ndarray):
        _assert_same_bits(a, b, where)
    elif isinstance(a, np.random.SeedSequence):
        assert (a.spawn_key, a.pool_size) == (b.spawn_key, b.pool_size), where
        assert np.array_equal(a.generate_state(8), b.generate_state(8)), where
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            _assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif hasattr(a, "__dataclass_fields__"):
        for field in fields(a):
            _assert_same(getattr(a, field.name), getattr(b, field.name), f"{where}.{field.name}")
    else:
        assert a == b, where


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_run_round_trip_is_bit_for_bit_with_nan_samples(tmp_path, run_with_gaps, suffix):
    path = tmp_path / f"run{suffix}"
    export.save(path, run_with_gaps)
    loaded = export.load(path)
    _assert_same(run_with_gaps, loaded)
    assert np.isnan(loaded.measurements.values).sum() == 2
    assert not loaded.x.flags.writeable


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_batch_round_trip_is_bit_for_bit(tmp_path, batch, suffix):
    path = tmp_path / f"batch{suffix}"
    export.save(str(path), batch)
    loaded = export.load(str(path))
    _assert_same(batch, loaded)
    assert loaded.measurements.runs == 3
    _assert_same(batch.run(2).measurements, loaded.run(2).measurements)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_loaded_scenario_and_seed_simulate_the_same_run(tmp_path, suffix):
    # The scenario, its vehicle and the seed come back well enough to make the run again.
    run = simulate(_short_case(0.5), 4)
    export.save(tmp_path / f"run{suffix}", run)
    loaded = export.load(tmp_path / f"run{suffix}")
    assert loaded.scenario.params == VehicleParams(mp=18.0)
    assert loaded.scenario.sensors == run.scenario.sensors
    again = simulate(loaded.scenario, loaded.seed)
    _assert_same_bits(run.x, again.x, "x")
    _assert_same_bits(run.measurements.values, again.measurements.values, "values")


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_loaded_batch_seeds_make_the_batch_again(tmp_path, suffix):
    batch = simulate_many(_short_case(0.3), 2, 9, progress=False)
    export.save(tmp_path / f"batch{suffix}", batch)
    loaded = export.load(tmp_path / f"batch{suffix}")
    again = simulate_batch(loaded.scenario, loaded.seeds, progress=False)
    _assert_same_bits(batch.x, again.x, "x")


def test_matlab_sees_runs_by_time_by_state(tmp_path, batch):
    # What MATLAB's load gives, read without agv: the layout the module's docstring states.
    export.save(tmp_path / "batch.mat", batch)
    raw = scipy.io.loadmat(tmp_path / "batch.mat", simplify_cells=False, squeeze_me=False)
    np.testing.assert_array_equal(raw["x"], batch.x)
    assert raw["x"].shape == (3, batch.t.size, 6)
    assert raw["t"].shape == (batch.t.size, 1)
    simple = scipy.io.loadmat(tmp_path / "batch.mat", simplify_cells=True)
    stream = simple["measurements"]
    assert stream["values"].shape == (3, len(batch.measurements))
    assert list(stream["sensors"]) == batch.measurements.sensors.tolist()
    assert simple["scenario"]["sensors"][1]["period"] == 0.08
    assert simple["scenario"]["params"]["mp"] == 18.0
    assert simple["variant"] == "derived"


def test_npz_names_the_nested_fields_by_path(tmp_path, batch):
    export.save(tmp_path / "batch.npz", batch)
    with np.load(tmp_path / "batch.npz", allow_pickle=False) as archive:
        np.testing.assert_array_equal(archive["measurements/values"], batch.measurements.values)
        assert float(archive["scenario/sensors/1/period"]) == 0.08
        assert export.SCHEMA_NAME in archive.files


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_filter_and_smoother_results_round_trip(tmp_path, suffix):
    # Results of other modules: settings in a dict, an optional Jacobian that is None for
    # the UKF, event arrays of bool and of sensor names padded with "".
    short = simulate_many(_short_case(0.5), 2, 3, progress=False)
    filtered = ekf(short.measurements, short.scenario, short.x0_estimate, components=1)
    for result in (
        rts(filtered),
        ukf(short.measurements, short.scenario, short.x0_estimate, components=1),
    ):
        export.save(tmp_path / f"result{suffix}", result)
        _assert_same(result, export.load(tmp_path / f"result{suffix}"))


# Generic dataclasses --------------------------------------------------------------------


@dataclass(frozen=True)
class Inner:
    label: str
    weights: np.ndarray


@dataclass(frozen=True)
class Holder:
    """Every kind of field the module promises to keep."""

    flag: bool
    count: int
    scale: float
    nothing: None
    empty_text: str
    names: np.ndarray
    grid: np.ndarray
    mask: np.ndarray
    small: np.ndarray
    one: tuple
    pair: tuple
    empty: tuple
    rows: list
    table: dict
    empty_table: dict
    inner: Inner
    seeds: tuple


def _holder():
    return Holder(
        flag=True,
        count=-3,
        scale=2.5e-300,
        nothing=None,
        empty_text="",
        names=np.array([["a", "bc"], ["", "def"]]),
        grid=np.arange(24, dtype=np.int32).reshape(2, 3, 4),
        mask=np.array([True, False, True]),
        small=np.array([[np.nan]], dtype=np.float32),
        one=(Inner("only", np.array([1.0, -0.0])),),
        pair=(np.zeros((1, 2)), np.ones((1, 2))),
        empty=(),
        rows=["a", 1, 1.5],
        table={"ekf": np.array([1.0, np.inf]), "ukf_rts": {"nested": "yes"}},
        empty_table={},
        inner=Inner("w", np.array(3.0)),
        seeds=(5, np.random.SeedSequence([1, 2**70], spawn_key=(3, 4), pool_size=8)),
    )


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_any_dataclass_round_trips(tmp_path, suffix):
    holder = _holder()
    export.save(tmp_path / f"holder{suffix}", holder)
    loaded = export.load(tmp_path / f"holder{suffix}", classes=[Holder, Inner])
    _assert_same(holder, loaded)


def test_a_class_outside_the_package_is_loaded_only_when_named(tmp_path):
    export.save(tmp_path / "holder.npz", _holder())
    with pytest.raises(ValueError, match=r"Holder.*classes="):
        export.load(tmp_path / "holder.npz")
    with pytest.raises(ValueError, match=r"Inner.*classes="):
        export.load(tmp_path / "holder.npz", classes=[Holder])


# Bad arguments --------------------------------------------------------------------------


@dataclass(frozen=True)
class Bad:
    value: object


@pytest.mark.parametrize(
    ("value", "error", "match"),
    [
        ({1, 2}, TypeError, r"result\.value: cannot save a set"),
        (np.array([object()]), TypeError, r"result\.value: cannot save an array of dtype object"),
        ((1, [2, {"k": 1j}]), TypeError, r"result\.value\[1\]\[1\]\['k'\]: cannot save a complex"),
        ({"ekf-report": 1}, ValueError, r"result\.value\['ekf-report'\].*not a MATLAB name"),
        ({1: 1}, ValueError, "not a MATLAB name"),
        (2**63, ValueError, "does not fit in 64 bits"),
    ],
)
def test_save_names_the_field_it_cannot_store(tmp_path, value, error, match):
    with pytest.raises(error, match=match):
        export.save(tmp_path / "bad.npz", Bad(value))


def test_save_and_load_reject_bad_paths_and_objects(tmp_path, batch):
    with pytest.raises(ValueError, match="path must end in one of"):
        export.save(tmp_path / "batch.h5", batch)
    with pytest.raises(TypeError, match="path must be"):
        export.save(3, batch)
    with pytest.raises(TypeError, match="result must be a dataclass instance"):
        export.save(tmp_path / "x.npz", batch.x)
    with pytest.raises(TypeError, match="result must be a dataclass instance"):
        export.save(tmp_path / "x.npz", Holder)
    np.savez(tmp_path / "plain.npz", x=np.zeros(2))
    with pytest.raises(ValueError, match="agv_schema"):
        export.load(tmp_path / "plain.npz")


@pytest.fixture(scope="module")
def monte_carlo_result():
    """Three short runs of a filter, its smoother and a gated Gaussian-sum UKF: dicts of
    arrays by configuration, None for the smoother's innovations, integer degrees of
    freedom, CPU times, and the scenario with its vehicle."""
    from agv.montecarlo import Configuration, monte_carlo

    plain = {"method": "rk4", "timing": "exact", "components": 1, "gate": None}
    configurations = {
        "ekf": Configuration("ekf", plain),
        "rts": Configuration("ekf", plain, smooth=True),
        "gs3_ukf": Configuration("ukf", {**plain, "components": 3, "gate": 0.999}),
    }
    return monte_carlo(_short_case(0.3), configurations, 3, 5, chunk=2, progress=False)


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_monte_carlo_result_round_trips_bit_for_bit(tmp_path, monte_carlo_result, suffix):
    export.save(tmp_path / f"mc{suffix}", monte_carlo_result)
    loaded = export.load(tmp_path / f"mc{suffix}")
    _assert_same(monte_carlo_result, loaded)
    assert loaded.nis["rts"] is None
    np.testing.assert_array_equal(
        loaded.average_nees("gs3_ukf"), monte_carlo_result.average_nees("gs3_ukf")
    )


def test_matlab_sees_a_monte_carlo_result_as_structs_of_configurations(
    tmp_path, monte_carlo_result
):
    export.save(tmp_path / "mc.mat", monte_carlo_result)
    simple = scipy.io.loadmat(tmp_path / "mc.mat", simplify_cells=True)
    steps = monte_carlo_result.t.size
    assert simple["errors"]["ekf"].shape == (3, steps, 6)  # runs x time x state
    assert simple["variances"]["gs3_ukf"].shape == (3, steps, 6)
    assert simple["nees"]["rts"].shape == (3, steps)
    assert simple["nis"]["ekf"].shape == simple["dof"]["ekf"].shape
    assert simple["nis"]["rts"].size == 0  # a smoother has no innovations
    assert list(simple["names"]) == ["ekf", "rts", "gs3_ukf"]
    assert simple["seconds"]["ekf"] == monte_carlo_result.seconds["ekf"]
