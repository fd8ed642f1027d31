"""Precomputed studies: every stored one reproduces its check runs; the mechanism itself.

The first test is the one every study relies on: for each study under ``studies/`` its
script and its data are both there, and a fresh computation of the runs it names in
``check_runs`` equals the stored ones to the study's own tolerance (see ``agv.studies``
for why there is one). The others run a small study in a temporary folder.
"""

from __future__ import annotations

import dataclasses
import json
import textwrap
import time

import numpy as np
import pytest

import agv
from agv import studies

SMALL = '''
"""End states of a 0.3 s case study, for the tests of agv.studies."""
import dataclasses

import agv
from agv.studies import run_seeds

META = {"description": "test study", "runs": 5, "seed": 11, "chunk": 2, "rtol": 1e-9,
        "scenario": "case study, 0.3 s"}


def compute(run_indices):
    scenario = dataclasses.replace(agv.case_study(), duration=0.3)
    batch = agv.simulate_batch(scenario, run_seeds(META["seed"], run_indices), progress=False)
    return {"end": batch.x[:, -1], "start_estimate": batch.x0_estimate}
'''


def test_every_stored_study_recomputes_its_check_runs():
    every = sorted(set(studies.names()) | set(studies.stored()))
    problems = {}
    for name in every:
        if name not in studies.names():
            problems[name] = ["data stored without a script"]
        elif name not in studies.stored():
            problems[name] = [f"script without data: run make study NAME={name}"]
        else:
            found = studies.recompute(name)
            if found:
                problems[name] = found
    assert not problems, problems


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("studies")
    (path / "small.py").write_text(textwrap.dedent(SMALL), encoding="utf-8")
    started = time.process_time()
    studies.run("small", directory=path, progress=False, report=lambda line: None)
    (path / "cpu_seconds.txt").write_text(repr(time.process_time() - started), encoding="utf-8")
    return path


def test_a_study_stores_every_run_with_how_it_was_made(folder):
    study = studies.load("small", folder)
    assert study.runs == 5
    assert study["end"].shape == (5, 6) and study["start_estimate"].shape == (5, 6)
    assert not study["end"].flags.writeable
    meta = study.meta
    assert meta["seed"] == 11 and meta["scenario"] == "case study, 0.3 s"
    assert meta["check_runs"] == [0, 2, 4]
    assert meta["agv_version"] == agv.__version__ and meta["numpy"] == np.__version__
    assert len(meta["script_sha256"]) == 64
    # The recorded CPU time is the run's own (to the millisecond), measured around it here too.
    measured = float((folder / "cpu_seconds.txt").read_text(encoding="utf-8"))
    assert 0 < meta["cpu_seconds"] <= measured + 0.002
    assert meta["arrays"]["end"] == {"shape": [5, 6], "dtype": "float64"}


def test_run_i_is_simulate_manys_run_i_in_whichever_chunk(folder):
    """The seeds are simulate_many's; chunks of two give each run as a batch of five does
    (to the integrator's round-off: the runs of a batch share the step size)."""
    scenario = dataclasses.replace(agv.case_study(), duration=0.3)
    many = agv.simulate_many(scenario, 5, 11, progress=False)
    study = studies.load("small", folder)
    np.testing.assert_array_equal(study["start_estimate"], many.x0_estimate)
    np.testing.assert_allclose(study["end"], many.x[:, -1], rtol=0, atol=1e-9)


def test_the_recomputation_agrees_and_notices_a_change(folder, tmp_path):
    assert studies.recompute("small", folder) == []
    copy = tmp_path / "copy"
    (copy / "data").mkdir(parents=True)
    (copy / "small.py").write_text(textwrap.dedent(SMALL), encoding="utf-8")
    data, info = studies.data_paths("small", folder)
    arrays = dict(np.load(data))
    arrays["end"] = arrays["end"].copy()
    arrays["end"][2, 0] += 1e-6  # run 2 is a check run
    np.savez(copy / "data" / "small.npz", **arrays)
    (copy / "data" / "small.json").write_text(info.read_text())
    (problem,) = studies.recompute("small", copy)
    assert problem.startswith("end: 1 of 18 values differ")
    # A script whose runs no longer match its data says so without recomputing.
    (copy / "small.py").write_text(textwrap.dedent(SMALL).replace('"runs": 5', '"runs": 6'))
    (problem,) = studies.recompute("small", copy)
    assert "META['runs'] is 6" in problem and "make study NAME=small" in problem


def test_two_workers_store_the_same_runs(folder, tmp_path):
    (tmp_path / "small.py").write_text(textwrap.dedent(SMALL), encoding="utf-8")
    studies.run("small", workers=2, directory=tmp_path, progress=False, report=lambda _: None)
    one, two = studies.load("small", folder), studies.load("small", tmp_path)
    for key in one.arrays:
        np.testing.assert_array_equal(two[key], one[key])
    assert json.loads(studies.data_paths("small", tmp_path)[1].read_text())["workers"] == 2


def test_missing_and_bad_studies_are_named(tmp_path):
    with pytest.raises(ValueError, match="make study NAME=absent"):
        studies.load("absent", tmp_path)
    with pytest.raises(ValueError, match="name"):
        studies.load("../x", tmp_path)
    with pytest.raises(TypeError, match="name"):
        studies.load(3, tmp_path)
    with pytest.raises(ValueError, match="no study script"):
        studies.load_script("absent", tmp_path)
    bad = {
        "nometa": "def compute(run_indices):\n    return {}\n",
        "noseed": 'META = {"description": "", "runs": 2}\ndef compute(i):\n    return {}\n',
        "nocompute": 'META = {"description": "", "runs": 2, "seed": 1}\n',
        "badcheck": 'META = {"description": "", "runs": 2, "seed": 1, "check_runs": [2]}\n'
        "def compute(i):\n    return {}\n",
    }
    messages = {
        "nometa": "META must be a dict",
        "noseed": "no 'seed'",
        "nocompute": "no compute",
        "badcheck": "check run 2",
    }
    for name, text in bad.items():
        (tmp_path / f"{name}.py").write_text(text)
        with pytest.raises(ValueError, match=messages[name]):
            studies.load_script(name, tmp_path)


def test_compute_must_return_one_row_per_run(tmp_path):
    script = 'META = {"description": "", "runs": 3, "seed": 1}\n'
    script += 'def compute(run_indices):\n    return {"value": [1.0, 2.0]}\n'
    (tmp_path / "short.py").write_text(script)
    with pytest.raises(ValueError, match="one row per run"):
        studies.run("short", directory=tmp_path, progress=False)
    with pytest.raises(ValueError, match="seed"):
        studies.run_seeds(-1, [0])


def test_a_script_with_a_check_is_checked_by_it(folder, tmp_path):
    """A study too heavy to recompute defines check(study); recompute calls it instead of
    recomputing the check runs, and reports what it finds."""
    check = """

def check(study):
    return [] if study["end"].shape == (5, 6) else ["wrong shape"]
"""
    (tmp_path / "data").mkdir()
    for suffix in (".npz", ".json"):
        source = studies.data_paths("small", folder)[0].with_suffix(suffix)
        (tmp_path / "data" / source.name).write_bytes(source.read_bytes())
    (tmp_path / "small.py").write_text(textwrap.dedent(SMALL) + check, encoding="utf-8")
    assert studies.recompute("small", tmp_path) == []
    failing = check.replace("(5, 6)", "(5, 7)")
    (tmp_path / "small.py").write_text(textwrap.dedent(SMALL) + failing, encoding="utf-8")
    assert studies.recompute("small", tmp_path) == ["wrong shape"]
    (tmp_path / "small.py").write_text(textwrap.dedent(SMALL) + "\ncheck = 1\n")
    with pytest.raises(ValueError, match="check must be a function"):
        studies.load_script("small", tmp_path)
