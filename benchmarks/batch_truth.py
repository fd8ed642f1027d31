"""Time the batched truth: many runs of the report's case study in one stacked integration.

Run from the repository root: ``.venv/bin/python benchmarks/batch_truth.py [--runs 1 100
1000] [--repeats 3] [--compare 10] [--seed 0]``. After one warm-up run (which pays for
deriving and compiling the model) it prints, for each batch size:

* the median wall-clock time of ``simulate_many(case_study(), runs, seed)`` over the
  repeats, and the median CPU time of the process (less disturbed by other jobs on a shared
  machine), per run, and against ``runs`` single runs (the median of ``simulate`` timed
  alone, times ``runs``);
* the solver's work: pieces, steps per piece, right-hand side evaluations per piece (by
  counting what each ``solve_ivp`` call returns), and the time spent in
  ``agv.model.continuous_dynamics``, the vehicle's equations, out of the whole;
* the peak memory that ``tracemalloc`` sees during the call (numpy reports its arrays to
  it), and the size of the arrays in the result.

Then it simulates ``--compare`` runs of the largest batch alone, with ``simulate(scenario,
batch.seeds[i])``, and prints the largest difference from the batch: positions, all states,
measurements. Last, it times :func:`agv.export.save` and :func:`agv.export.load` of the
largest batch in each format, in a temporary folder, and gives the file sizes.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
import tracemalloc
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from agv import export, model, simulation
from agv.scenario import Scenario, case_study
from agv.simulation import Batch, simulate, simulate_many


def median_time(function: Callable[[], Any], repeats: int) -> tuple[float, float]:
    """Median wall-clock and CPU seconds of ``function()`` over ``repeats`` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        function()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall), statistics.median(cpu)


@contextmanager
def instrumented() -> Iterator[tuple[list[tuple[int, int]], list[float]]]:
    """Record (steps, right-hand side evaluations) of every ``solve_ivp`` call inside, and
    the seconds of every call to the model's dynamics."""
    calls: list[tuple[int, int]] = []
    seconds: list[float] = []
    solver, dynamics = simulation.solve_ivp, model.continuous_dynamics

    def counted(*args: Any, **kwargs: Any) -> Any:
        solution = solver(*args, **kwargs)
        calls.append((solution.t.size - 1, solution.nfev))
        return solution

    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        result = dynamics(*args, **kwargs)
        seconds.append(time.perf_counter() - start)
        return result

    simulation.solve_ivp, model.continuous_dynamics = counted, timed
    try:
        yield calls, seconds
    finally:
        simulation.solve_ivp, model.continuous_dynamics = solver, dynamics


def result_bytes(batch: Batch) -> int:
    """Bytes of the arrays a batch holds."""
    arrays = [batch.t, batch.x, batch.u_nominal, batch.input_noise, batch.u_applied]
    arrays += [batch.work, batch.x0_estimate]
    for stream in (batch.measurements, batch.true_measurements):
        arrays += [stream.times, stream.sensors, stream.values]
    return sum(array.nbytes for array in arrays)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[1, 100, 1000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--compare", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    scenario = case_study()
    simulate(scenario, args.seed)
    single, single_cpu = median_time(lambda: simulate(scenario, args.seed), args.repeats)
    print(f"simulate(case_study(), {args.seed}): median {single:.2f} s (CPU {single_cpu:.2f} s)")
    batch = None
    for runs in args.runs:

        def call(runs: int = runs) -> Batch:
            return simulate_many(scenario, runs, args.seed, progress=False)

        seconds, cpu = median_time(call, args.repeats)
        start = time.perf_counter()
        with instrumented() as (calls, in_model):
            call()
        whole = time.perf_counter() - start
        steps, evaluations = np.array(calls).T
        tracemalloc.start()
        batch = call()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        print(
            f"{runs:5d} runs: median {seconds:.2f} s (CPU {cpu:.2f} s), "
            f"{1e3 * seconds / runs:.1f} ms per run, "
            f"{runs * single / seconds:.1f} times faster than {runs} single runs; "
            f"{steps.size} pieces, steps per piece mean {steps.mean():.2f} max {steps.max()}, "
            f"{evaluations.sum()} evaluations ({evaluations.mean():.1f} per piece), "
            f"{100 * sum(in_model) / whole:.0f} % of the time in the model's dynamics; "
            f"peak memory {peak / 2**20:.0f} MiB, result {result_bytes(batch) / 2**20:.0f} MiB"
        )
    if batch is None:
        return
    if args.compare:
        compare(scenario, batch, args.compare)
    time_export(batch)


def compare(scenario: Scenario, batch: Batch, count: int) -> None:
    """Print the largest difference between ``count`` runs of ``batch`` and their single runs."""
    picked = np.unique(np.linspace(0, batch.runs - 1, count).astype(int))
    worst = {"position, m": 0.0, "any state": 0.0, "measurement": 0.0}
    for i in picked:
        alone = simulate(scenario, batch.seeds[i])
        run = batch.run(int(i))
        difference = np.abs(run.x - alone.x)
        worst["position, m"] = max(worst["position, m"], difference[:, :2].max())
        worst["any state"] = max(worst["any state"], difference.max())
        spread = np.abs(run.measurements.values - alone.measurements.values).max()
        worst["measurement"] = max(worst["measurement"], spread)
    report = ", ".join(f"{name} {value:.1e}" for name, value in worst.items())
    print(f"largest batch - single difference over {picked.size} of {batch.runs} runs: {report}")


def time_export(batch: Batch) -> None:
    """Print how long saving and loading ``batch`` take in each format, and the file sizes."""
    with tempfile.TemporaryDirectory() as folder:
        for suffix in export.FORMATS:
            path = Path(folder) / f"batch{suffix}"
            start = time.perf_counter()
            export.save(path, batch)
            saved = time.perf_counter() - start
            start = time.perf_counter()
            export.load(path)
            loaded = time.perf_counter() - start
            size = os.path.getsize(path) / 2**20
            print(
                f"export of {batch.runs} runs to {suffix}: save {saved:.2f} s, "
                f"load {loaded:.2f} s, {size:.0f} MiB"
            )


if __name__ == "__main__":
    main()
