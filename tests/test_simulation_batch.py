"""Tests of agv.simulation's batches: each run of a batch is its single run, within tolerance."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from agv import model, simulation
from agv.measurements import Measurements
from agv.scenario import case_study
from agv.simulation import Batch, Run, input_pieces, simulate, simulate_batch, simulate_many

BATCH_ARRAYS = ("x", "input_noise", "u_applied", "work", "x0_estimate")
SHARED_ARRAYS = ("t", "u_nominal")


def _short_case(duration=2.0):
    return replace(case_study(), duration=duration)


@pytest.fixture(scope="module")
def case_batch():
    """Three runs of the whole 30 s case study, spawned from seed 4."""
    return simulate_many(case_study(), 3, 4, progress=False)


@pytest.fixture(scope="module")
def case_singles(case_batch):
    # The children built independently of simulate_many, as its docstring says they are.
    return [
        simulate(case_study(), np.random.SeedSequence(4, spawn_key=(i,)))
        for i in range(case_batch.runs)
    ]


# Each run is its single run -------------------------------------------------------------


def test_each_run_of_a_batch_is_its_single_run_within_a_micrometre(case_batch, case_singles):
    # The stacked system's step sizes differ from a single run's, so the truths differ at
    # the level of the tolerances (1e-9); the trajectory is sensitive enough that a wrong
    # input, seed or cut would move it by metres.
    for i, single in enumerate(case_singles):
        run = case_batch.run(i)
        np.testing.assert_allclose(run.x, single.x, rtol=0, atol=1e-6)
        np.testing.assert_allclose(run.work, single.work, rtol=1e-6, atol=1e-6)
        for name in ("measurements", "true_measurements"):
            a, b = getattr(run, name), getattr(single, name)
            np.testing.assert_array_equal(a.times, b.times)
            assert a.sensors.tolist() == b.sensors.tolist()
            np.testing.assert_allclose(a.values, b.values, rtol=0, atol=1e-6)


def test_each_run_draws_what_its_single_run_draws(case_batch, case_singles):
    for i, single in enumerate(case_singles):
        run = case_batch.run(i)
        for name in ("input_noise", "u_applied", "x0_estimate"):
            np.testing.assert_array_equal(getattr(run, name), getattr(single, name), name)
        # The sensor noise is the same draw: it differs only by the rounding of
        # (truth + noise) - truth, while another draw would differ by its 0.01 to 0.03 spread.
        noise = run.measurements.values - run.true_measurements.values
        single_noise = single.measurements.values - single.true_measurements.values
        np.testing.assert_allclose(noise, single_noise, rtol=0, atol=1e-12)


def test_the_runs_of_a_batch_differ(case_batch):
    for name in ("x", "input_noise", "x0_estimate"):
        values = getattr(case_batch, name)
        assert not np.array_equal(values[0], values[1]), name
    assert not np.array_equal(case_batch.measurements.values[0], case_batch.measurements.values[1])


# Seeds ----------------------------------------------------------------------------------


def test_simulate_many_spawns_its_seeds_from_the_parent_and_leaves_it_alone():
    parent = np.random.SeedSequence(12)
    batch = simulate_many(_short_case(0.5), 3, parent, progress=False)
    assert parent.n_children_spawned == 0
    expected = np.random.SeedSequence(12).spawn(3)
    for seed, child in zip(batch.seeds, expected, strict=True):
        assert (seed.entropy, seed.spawn_key) == (child.entropy, child.spawn_key)


def test_the_first_runs_do_not_depend_on_how_many_follow():
    scenario = _short_case(0.5)
    few = simulate_many(scenario, 2, 3, progress=False)
    more = simulate_many(scenario, 4, 3, progress=False)
    for name in ("input_noise", "x0_estimate"):
        np.testing.assert_array_equal(getattr(few, name), getattr(more, name)[:2])


def test_same_seeds_give_the_same_batch_bit_for_bit():
    scenario = _short_case()
    a = simulate_batch(scenario, [5, np.random.SeedSequence(6)], progress=False)
    b = simulate_batch(scenario, [5, np.random.SeedSequence(6)], progress=False)
    for name in (*BATCH_ARRAYS, *SHARED_ARRAYS):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), name)
    np.testing.assert_array_equal(a.measurements.values, b.measurements.values)


# The result -----------------------------------------------------------------------------


def test_batch_shapes_and_read_only():
    scenario = _short_case()
    batch = simulate_batch(scenario, range(4), progress=False)
    n = scenario.n_steps
    assert isinstance(batch, Batch) and batch.runs == 4 and batch.seeds == (0, 1, 2, 3)
    assert batch.t.shape == (n + 1,)
    assert batch.x.shape == (4, n + 1, 6)
    assert batch.u_nominal.shape == (n, 2)
    assert batch.input_noise.shape == batch.u_applied.shape == (4, n, 2)
    assert batch.work.shape == (4, n + 1)
    assert batch.x0_estimate.shape == (4, 6)
    for name in ("measurements", "true_measurements"):
        stream = getattr(batch, name)
        assert isinstance(stream, Measurements) and stream.runs == 4
    for name in (*BATCH_ARRAYS, *SHARED_ARRAYS):
        assert not getattr(batch, name).flags.writeable, name
    np.testing.assert_array_equal(batch.x[:, 0], np.broadcast_to(scenario.x0, (4, 6)))
    np.testing.assert_array_equal(batch.u_applied, batch.u_nominal + batch.input_noise)


def test_run_picks_one_run_of_the_batch():
    batch = simulate_batch(_short_case(0.5), [3, 1, 2], progress=False)
    run = batch.run(1)
    assert isinstance(run, Run) and run.seed == 1 and run.scenario is batch.scenario
    np.testing.assert_array_equal(run.x, batch.x[1])
    np.testing.assert_array_equal(run.input_noise, batch.input_noise[1])
    np.testing.assert_array_equal(run.measurements.values, batch.measurements.values[1])
    np.testing.assert_array_equal(batch.run(-1).x, batch.x[2])
    with pytest.raises(IndexError, match="index"):
        batch.run(3)
    with pytest.raises(TypeError, match="index"):
        batch.run(1.0)


def test_samples_inside_a_piece_are_the_truth_at_their_time():
    # The encoder's samples off the grid come from the solver's dense output. Integrate to
    # each one separately, from the grid point before it, and compare.
    scenario = _short_case(3.0)
    batch = simulate_batch(scenario, [1, 2], progress=False)
    cuts, inputs = input_pieces(scenario, batch.input_noise)
    times, values = batch.true_measurements.of("psi")
    checked = 0
    for j in np.flatnonzero(~np.isin(times, cuts)):
        piece = np.searchsorted(cuts, times[j]) - 1
        k = np.searchsorted(batch.t, cuts[piece])
        if batch.t[k] != cuts[piece]:
            continue  # the piece starts at a profile edge, not at a grid point
        for r in range(batch.runs):
            solution = solve_ivp(
                lambda _t, x, u=inputs[r, piece]: model.continuous_dynamics(x, u),
                (cuts[piece], times[j]),
                batch.x[r, k],
                method="DOP853",
                rtol=1e-12,
                atol=1e-12,
            )
            assert abs(solution.y[3, -1] - values[r, j]) < 1e-8
        checked += 1
    assert checked > 20


@pytest.mark.parametrize("method", ["Radau", "LSODA"])
def test_implicit_methods_give_each_single_run(method):
    scenario = _short_case(1.0)
    batch = simulate_batch(scenario, [1, 2, 3], integrator=method, progress=False)
    for i, seed in enumerate(batch.seeds):
        single = simulate(scenario, seed, integrator=method)
        np.testing.assert_allclose(batch.x[i], single.x, rtol=0, atol=1e-6)


# Progress -------------------------------------------------------------------------------


@pytest.fixture
def bars(monkeypatch):
    """tqdm replaced by a recorder of each bar's keyword arguments and iterations."""
    records = []

    def recording_bar(iterable, **kwargs):
        record = {"kwargs": kwargs, "count": 0}
        records.append(record)
        for item in iterable:
            record["count"] += 1
            yield item

    monkeypatch.setattr(simulation, "tqdm", recording_bar)
    return records


@pytest.mark.parametrize("progress", [True, False])
def test_progress_bar_runs_over_the_pieces(bars, progress):
    scenario = _short_case(1.0)
    simulate_batch(scenario, [0], progress=progress)
    (bar,) = bars
    cuts, _ = input_pieces(scenario, np.zeros((scenario.n_steps, 2)))
    assert bar["count"] == cuts.size - 1
    # Off means off; on leaves tqdm's default, which TQDM_DISABLE sets, untouched.
    assert bar["kwargs"].get("disable") is (None if progress else True)


def test_simulate_shows_no_progress_bar(bars):
    simulate(_short_case(0.2), 0)
    assert bars[0]["kwargs"]["disable"] is True


# Bad arguments --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("seeds", "error", "match"),
    [
        ([], ValueError, "seeds must not be empty"),
        (5, TypeError, "seeds must be a sequence"),
        ("12", TypeError, "seeds must be a sequence"),
        (None, TypeError, "seeds must be a sequence"),
        ([1, -1], ValueError, r"seeds\[1\] must be non-negative"),
        ([1, 1.5], TypeError, r"seeds\[1\] must be an int"),
        ([True], TypeError, r"seeds\[0\] must be an int"),
    ],
)
def test_simulate_batch_rejects_bad_seeds(seeds, error, match):
    with pytest.raises(error, match=match):
        simulate_batch(_short_case(0.1), seeds, progress=False)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        (dict(runs=0, seed=1), ValueError, "runs must be at least 1"),
        (dict(runs=-3, seed=1), ValueError, "runs must be at least 1"),
        (dict(runs=2.0, seed=1), TypeError, "runs must be an integer"),
        (dict(runs=True, seed=1), TypeError, "runs must be an integer"),
        (dict(runs=2, seed=-1), ValueError, "seed must be non-negative"),
        (dict(runs=2, seed="1"), TypeError, "seed must be an int"),
        (dict(runs=2, seed=1, integrator="Euler"), ValueError, "integrator"),
        (dict(runs=2, seed=1, rtol=2.0), ValueError, "rtol"),
    ],
)
def test_simulate_many_rejects_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        simulate_many(_short_case(0.1), progress=False, **kwargs)


def test_batch_functions_reject_a_non_scenario():
    with pytest.raises(TypeError, match="scenario"):
        simulate_batch("case study", [0])
    with pytest.raises(TypeError, match="scenario"):
        simulate_many(None, 2, 0)


def test_a_prior_start_swaps_the_truth_and_the_estimate():
    scenario = _short_case()
    fixed = simulation.simulate_many(scenario, 3, 11, progress=False)
    prior = simulation.simulate_many(scenario, 3, 11, progress=False, start="prior")
    np.testing.assert_array_equal(prior.x[:, 0], fixed.x0_estimate)
    np.testing.assert_array_equal(prior.x0_estimate, np.broadcast_to(scenario.x0, (3, 6)))
    np.testing.assert_array_equal(prior.input_noise, fixed.input_noise)
    assert prior.start == "prior" and prior.run(1).start == "prior"
    # Started elsewhere, the truths differ.
    assert np.max(np.abs(prior.x[:, -1] - fixed.x[:, -1])) > 1e-3
    with pytest.raises(ValueError, match="start"):
        simulation.simulate_many(scenario, 2, 0, progress=False, start="random")
