"""Cost of the Van Trees bound per truth, and against the EKF linearised at the truth.

For each number of truths (drawn from the prior, ``simulate_many(..., start="prior")``,
simulated once and not timed), :func:`agv.van_trees.van_trees_bound` and
:func:`agv.bound.linearised_at_truth` run on the same truths in this process, in
alternation, ``--repeats`` times; the script prints the median CPU time of each
(``time.process_time``), per call and per truth, their ratio, and a least-squares line
``CPU = fixed + per_truth * truths`` for each. The bound's parameter grows by a noise block
every grid step, so its fixed part (the factorisations, independent of the truths) grows
steeply with the horizon: ``--duration`` shortens the case study to keep the run short, and
the printout names it.

Run from the repository root, one BLAS thread::

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 nice -n 19 .venv/bin/python benchmarks/van_trees.py
    ... benchmarks/van_trees.py --truths 20 40 80 --duration 30 --repeats 3
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np

import agv
from agv.bound import linearised_at_truth
from agv.van_trees import van_trees_bound

CONSTRUCTIONS = {"Van Trees bound": van_trees_bound, "linearised at the truth": linearised_at_truth}


def cpu_seconds(function, truths) -> float:
    """CPU time of one call, s."""
    started = time.process_time()
    function(truths)
    return time.process_time() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--truths", type=int, nargs="+", default=[20, 40, 80])
    parser.add_argument("--duration", type=float, default=10.0, help="horizon, s")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    options = parser.parse_args()
    scenario = dataclasses.replace(agv.case_study(), duration=options.duration)
    warm = agv.simulate_many(scenario, 5, 1, start="prior", progress=False)  # 5 groups
    for function in CONSTRUCTIONS.values():
        function(warm)
    median = {name: [] for name in CONSTRUCTIONS}
    for runs in options.truths:
        truths = agv.simulate_many(scenario, runs, options.seed, start="prior", progress=False)
        times = {name: [] for name in CONSTRUCTIONS}
        for _ in range(options.repeats):
            for name, function in CONSTRUCTIONS.items():
                times[name].append(cpu_seconds(function, truths))
        for name in CONSTRUCTIONS:
            median[name].append(float(np.median(times[name])))
        bound, linearised = (median[name][-1] for name in CONSTRUCTIONS)
        print(
            f"{runs:4d} truths: Van Trees {bound:.2f} s CPU ({bound / runs:.3f} s per truth), "
            f"linearised {linearised:.2f} s ({linearised / runs:.4f} s per truth), "
            f"ratio {bound / linearised:.1f}"
        )
    for name in CONSTRUCTIONS if len(set(options.truths)) > 1 else ():
        per_truth, fixed = np.polyfit(options.truths, median[name], 1)
        print(f"{name}: CPU = {fixed:.2f} s + {per_truth:.4f} s per truth (least squares)")
    print(
        f"case study cut at {options.duration:g} s ({scenario.grid.size - 1} steps), median of "
        f"{options.repeats} alternating repeats, load {os.getloadavg()}, "
        f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}"
    )


if __name__ == "__main__":
    main()
