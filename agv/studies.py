"""Precomputed studies: runs too heavy to execute on every build, computed once and stored.

A study is one script ``studies/NAME.py`` at the top of the repository. ``make study
NAME=...`` (or ``make studies`` for all) runs it through :func:`run` and writes two small
files that git keeps: ``studies/data/NAME.npz``, the per-run arrays, and
``studies/data/NAME.json``, how they were made (the script and its SHA-256, the seed, the
number of runs, the package's version and git commit, the numpy, scipy and Python
versions, the CPU time, the date). A chapter reads the result with :func:`load` and says
that it does; ``tests/test_studies.py`` recomputes a few runs of every stored study and
compares them with the stored ones.

A study script
--------------
It defines two names and nothing is run on import:

``META``
    A dict: ``"description"`` (one sentence: what is computed, for which chapter),
    ``"runs"`` (how many) and ``"seed"`` (an int, the root of every random draw) are
    required. Optional: ``"chunk"``, runs per call of ``compute`` (default 10);
    ``"check_runs"``, the runs the test recomputes (default the first, the middle and the
    last); ``"rtol"`` and ``"atol"``, the tolerance of that comparison (default 1e-9 and
    0). Anything else JSON can hold (the scenario's name, the filters' settings) is
    stored as well.
``compute(run_indices) -> dict[str, numpy.ndarray]``
    The results of the runs ``run_indices`` (a sequence of ints), each array with one row
    per run along its first axis. Run ``i`` must draw its randomness from ``META["seed"]``
    and ``i`` alone, for instance through :func:`run_seeds`, so that a run computed in
    another chunk, or alone by the test, is the same run.
``check(study) -> list[str]``, optional
    For a study whose every run is too heavy to recompute in a test (an optimisation of
    tens of CPU minutes): a cheaper check of the stored runs (the objective evaluated
    again at a stored optimum, say), returning what disagrees. :func:`recompute` calls it
    instead of recomputing the check runs; the script's docstring says why it suffices.

Why a tolerance
---------------
The stored runs were computed on one machine; the test recomputes them on another (a
developer's, CI's) whose CPU may round the last bits of ``exp`` or ``sin`` differently, and
a batch of runs integrated together shares one step size, so a run's truth depends on its
chunk at the level of the integrator's tolerances (``agv.simulation``). A study's ``rtol``
and ``atol`` must cover that and no more: state in the script's docstring why they are
what they are. A study whose runs branch on a random draw (a particle filter's
resampling) should compare what does not branch, or few enough steps that it cannot.

Example::

    \"\"\"The EKF's squared errors over 200 runs of the case study (chapter 9).\"\"\"
    import numpy as np
    import agv
    from agv.studies import run_seeds

    META = {"description": "EKF squared errors, case study", "runs": 200, "seed": 7}

    def compute(run_indices):
        scenario = agv.case_study()
        batch = agv.simulate_batch(scenario, run_seeds(META["seed"], run_indices))
        result = agv.ekf(batch.measurements, scenario, batch.x0_estimate)
        return {"squared_error": (result.x - batch.x) ** 2}
"""

from __future__ import annotations

import datetime
import hashlib
import importlib.util
import json
import math
import multiprocessing
import platform
import re
import resource
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import scipy
from numpy.typing import NDArray
from tqdm import tqdm

from agv._checks import positive_integer

#: Where the study scripts are: ``studies/`` at the top of the repository.
STUDIES = Path(__file__).resolve().parent.parent / "studies"
#: A study's name: a Python module name of lower-case letters, digits and underscores.
_NAME = re.compile(r"[a-z][a-z0-9_]*")
#: Defaults of the optional ``META`` entries.
DEFAULT_CHUNK = 10
DEFAULT_RTOL = 1e-9
DEFAULT_ATOL = 0.0


@dataclass(frozen=True, eq=False)
class Study:
    """A stored study: its per-run arrays and how they were made.

    Attributes
    ----------
    name : str
        The study's name (its script is ``studies/NAME.py``).
    meta : dict
        The JSON record written with the data: the script's ``META`` and the provenance.
    arrays : dict of str to numpy.ndarray
        The per-run results, read-only, each with ``runs`` rows along its first axis.
    """

    name: str
    meta: Mapping[str, Any]
    arrays: Mapping[str, NDArray]

    @property
    def runs(self) -> int:
        """The number of runs stored."""
        return int(self.meta["runs"])

    def __getitem__(self, key: str) -> NDArray:
        return self.arrays[key]


def _check_name(name: object) -> str:
    if not isinstance(name, str):
        raise TypeError(f"name must be a string, got {type(name).__name__}")
    if not _NAME.fullmatch(name):
        raise ValueError(
            f"name must be a study's name (lower-case letters, digits, '_'), got {name!r}"
        )
    return name


def data_paths(name: str, directory: Path | None = None) -> tuple[Path, Path]:
    """The study's data file and metadata file: ``data/NAME.npz`` and ``data/NAME.json``."""
    folder = (STUDIES if directory is None else Path(directory)) / "data"
    name = _check_name(name)
    return folder / f"{name}.npz", folder / f"{name}.json"


def names(directory: Path | None = None) -> list[str]:
    """The studies that have a script, sorted."""
    folder = STUDIES if directory is None else Path(directory)
    return sorted(p.stem for p in folder.glob("*.py") if _NAME.fullmatch(p.stem))


def stored(directory: Path | None = None) -> list[str]:
    """The studies that have stored data (with or without a script), sorted."""
    folder = (STUDIES if directory is None else Path(directory)) / "data"
    return sorted(p.stem for p in folder.glob("*.json") if _NAME.fullmatch(p.stem))


def run_seeds(seed: int, run_indices: Sequence[int]) -> list[np.random.SeedSequence]:
    """Run ``i``'s seed: ``SeedSequence(seed, spawn_key=(i,))``, what
    :func:`agv.simulation.simulate_many` gives its run ``i`` from ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return [np.random.SeedSequence(int(seed), spawn_key=(int(i),)) for i in run_indices]


def load_script(name: str, directory: Path | None = None) -> ModuleType:
    """Import ``studies/NAME.py`` and check its ``META`` and ``compute``."""
    folder = STUDIES if directory is None else Path(directory)
    path = folder / f"{_check_name(name)}.py"
    if not path.is_file():
        raise ValueError(f"name {name!r} has no study script {path}")
    spec = importlib.util.spec_from_file_location(f"agv_study_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    meta = getattr(module, "META", None)
    if not isinstance(meta, dict):
        raise ValueError(f"study {name!r}: META must be a dict")
    for key in ("description", "runs", "seed"):
        if key not in meta:
            raise ValueError(f"study {name!r}: META has no {key!r}")
    positive_integer(meta["runs"], f"study {name!r}: META['runs']")
    run_seeds(meta["seed"], [])
    if not callable(getattr(module, "compute", None)):
        raise ValueError(f"study {name!r}: no compute(run_indices) function")
    if hasattr(module, "check") and not callable(module.check):
        raise ValueError(f"study {name!r}: check must be a function check(study)")
    for index in check_runs(meta):
        if not 0 <= index < meta["runs"]:
            raise ValueError(f"study {name!r}: check run {index} outside 0..{meta['runs'] - 1}")
    return module


def check_runs(meta: Mapping[str, Any]) -> list[int]:
    """The runs the test recomputes: ``META["check_runs"]``, or first, middle and last."""
    runs = int(meta["runs"])
    chosen = meta.get("check_runs", (0, runs // 2, runs - 1))
    return sorted({int(i) for i in chosen})


def tolerance(meta: Mapping[str, Any]) -> tuple[float, float]:
    """``(rtol, atol)`` of the recomputation check."""
    return float(meta.get("rtol", DEFAULT_RTOL)), float(meta.get("atol", DEFAULT_ATOL))


def compute_runs(module: ModuleType, run_indices: Sequence[int]) -> dict[str, NDArray]:
    """Call the script's ``compute`` and check what it returns: arrays, one row per run."""
    indices = [int(i) for i in run_indices]
    result = module.compute(indices)
    if not isinstance(result, Mapping) or not result:
        raise ValueError("compute must return a non-empty dict of arrays")
    arrays = {}
    for key, value in result.items():
        if not isinstance(key, str) or not _NAME.fullmatch(key):
            raise ValueError(f"compute returned a bad array name {key!r}")
        array = np.asarray(value)
        if array.ndim == 0 or array.shape[0] != len(indices):
            raise ValueError(
                f"compute's {key!r} must have one row per run ({len(indices)}), "
                f"got shape {array.shape}"
            )
        if array.dtype == object:
            raise ValueError(f"compute's {key!r} must be numbers, not objects")
        arrays[key] = array
    return arrays


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args], cwd=STUDIES.parent, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return done.stdout.strip()


def _provenance() -> dict[str, Any]:
    import agv

    commit = _git("rev-parse", "HEAD")
    changes = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "agv_version": agv.__version__,
        "git_commit": commit,
        "git_dirty": None if changes is None else bool(changes),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "processor": _processor(),
    }


def _processor() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _chunk(name: str, directory: Path | None, indices: list[int]) -> dict[str, NDArray]:
    return compute_runs(load_script(name, directory), indices)


def run(
    name: str,
    workers: int = 1,
    directory: Path | None = None,
    progress: bool = True,
    report: Callable[[str], None] = print,
) -> Path:
    """Compute every run of a study and store them; return the data file's path.

    Parameters
    ----------
    name : str
        The study (``studies/NAME.py``).
    workers : int
        Processes (forked) that compute chunks side by side; 1 computes in this one.
    directory : path, optional
        The studies folder, by default the repository's ``studies/``.
    progress : bool
        Show a progress bar over the chunks.
    report : callable
        Receives one line when the study is stored.
    """
    workers = positive_integer(workers, "workers")
    module = load_script(name, directory)
    meta = dict(module.META)
    runs = int(meta["runs"])
    chunk = positive_integer(meta.get("chunk", DEFAULT_CHUNK), f"study {name!r}: META['chunk']")
    pieces = [list(range(start, min(start + chunk, runs))) for start in range(0, runs, chunk)]
    script = Path(module.__file__)
    started_cpu, started_wall = _cpu_seconds(), time.perf_counter()
    bar = tqdm(total=runs, desc=name, disable=not progress)
    if workers == 1:
        parts = []
        for piece in pieces:
            parts.append(compute_runs(module, piece))
            bar.update(len(piece))
    else:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            futures = [pool.submit(_chunk, name, directory, piece) for piece in pieces]
            parts = []
            for future, piece in zip(futures, pieces, strict=True):
                parts.append(future.result())
                bar.update(len(piece))
    bar.close()
    keys = parts[0].keys()
    if any(part.keys() != keys for part in parts):
        raise ValueError(f"study {name!r}: compute returned different arrays for other runs")
    arrays = {key: np.concatenate([part[key] for part in parts]) for key in keys}
    record = {
        "name": name,
        "script": script.name,
        "script_sha256": hashlib.sha256(script.read_bytes()).hexdigest(),
        **meta,
        "check_runs": check_runs(meta),
        "rtol": tolerance(meta)[0],
        "atol": tolerance(meta)[1],
        "chunk": chunk,
        "workers": workers,
        "cpu_seconds": round(_cpu_seconds() - started_cpu, 3),
        "wall_seconds": round(time.perf_counter() - started_wall, 1),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        **_provenance(),
        "arrays": {
            key: {"shape": list(a.shape), "dtype": str(a.dtype)} for key, a in arrays.items()
        },
    }
    data, info = data_paths(name, directory)
    data.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(data, **arrays)
    info.write_text(json.dumps(record, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    size = data.stat().st_size / 2**20
    report(
        f"{name}: {runs} runs in {record['cpu_seconds']} s CPU "
        f"({record['wall_seconds']} s wall, {workers} worker(s)); {data} {size:.2f} MiB"
    )
    return data


def load(name: str, directory: Path | None = None) -> Study:
    """A stored study: ``studies/data/NAME.npz`` and its metadata.

    Raises
    ------
    ValueError
        If the study has not been computed (run ``make study NAME=...``), or its data do
        not match its metadata.
    """
    data, info = data_paths(name, directory)
    if not data.is_file() or not info.is_file():
        raise ValueError(f"study {name!r} is not stored: run make study NAME={name}")
    meta = json.loads(info.read_text(encoding="utf-8"))
    with np.load(data, allow_pickle=False) as stored_arrays:
        arrays = {key: stored_arrays[key] for key in stored_arrays.files}
    if set(arrays) != set(meta["arrays"]):
        raise ValueError(f"study {name!r}: {data} does not hold the arrays {info} lists")
    for array in arrays.values():
        if array.shape[0] != meta["runs"]:
            raise ValueError(f"study {name!r}: {data} does not hold {meta['runs']} runs")
        array.flags.writeable = False
    return Study(name, meta, arrays)


def recompute(name: str, directory: Path | None = None) -> list[str]:
    """Recompute a stored study's check runs; return what disagrees (empty: all agree).

    Each array of each check run is compared with the stored one, to the study's
    ``rtol`` and ``atol``, in a single call of ``compute`` over those runs; a script that
    defines ``check(study)`` is checked by it instead.
    """
    study = load(name, directory)
    module = load_script(name, directory)
    problems = []
    for key in ("runs", "seed"):
        if module.META[key] != study.meta[key]:
            problems.append(
                f"META[{key!r}] is {module.META[key]!r}, the data have {study.meta[key]!r}: "
                f"run make study NAME={name}"
            )
    if problems:
        return problems
    if hasattr(module, "check"):
        return list(module.check(study))
    indices = check_runs(study.meta)
    rtol, atol = tolerance(study.meta)
    fresh = compute_runs(module, indices)
    if set(fresh) != set(study.arrays):
        return [f"compute returns {sorted(fresh)}, the data hold {sorted(study.arrays)}"]
    for key, array in fresh.items():
        old = study[key][indices]
        if array.shape != old.shape:
            problems.append(f"{key}: shape {array.shape}, stored {old.shape}")
            continue
        same = np.isclose(array, old, rtol=rtol, atol=atol, equal_nan=True)
        if not np.all(same):
            worst = _worst(array, old)
            problems.append(
                f"{key}: {np.count_nonzero(~same)} of {same.size} values differ beyond "
                f"rtol={rtol:g}, atol={atol:g} (largest difference {worst:.3g})"
            )
    return problems


def _worst(a: NDArray, b: NDArray) -> float:
    difference = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    finite = difference[np.isfinite(difference)]
    return float(finite.max()) if finite.size else math.inf


def main(argv: list[str] | None = None) -> int:
    """``python -m agv.studies [NAME ...] [--workers N]``: run studies (all without names)."""
    import argparse

    parser = argparse.ArgumentParser(description="Compute and store precomputed studies.")
    parser.add_argument("names", nargs="*", help="studies to run (default: every script)")
    parser.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    args = parser.parse_args(argv)
    chosen = args.names or names()
    if not chosen:
        print(f"no study scripts in {STUDIES}")
    for name in chosen:
        run(name, workers=args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
