"""The cost of one run of the configuration that cannot lock itself out, against the
plain single EKF, side by side in one process.

Run from the repository root: ``.venv/bin/python benchmarks/robust_cost.py``, options
``--repeats N`` (5), ``--seeds S`` (5: seeds 0 to S - 1 of each ensemble).

One case-study run at a time, RK4, exact timing, ``store="grid"`` (what a Monte Carlo
evaluation keeps), on clean data, with these contenders:

* ``EKF``: ``agv.filters.ekf(..., **agv.filters.PLAIN)``, one Gaussian, no gate;
* ``robust EKF``: ``**agv.filters.ROBUST`` (target: robust / plain at most 2);
* ``default EKF``: the package's default, nine components and the mixture gate;
* ``UKF`` and ``robust UKF``: the same two configurations of :func:`agv.filters.ukf`.

The runs are those of ``--seeds`` seeds in each ensemble (truths from the prior, truths
at the origin): the reduction's cost depends on how fast a run's components collapse. The
machine is shared, so the repeats are interleaved (each repeat runs every contender on
every run once, in a rotating order) and each ratio is the median over repeats and runs
of the ratio within a repeat, in CPU time; the load average is printed before and after.
The script also prints how many components the robust EKF carries, averaged over the runs,
at a few times, and writes the ratios to ``benchmarks/results/robust_cost.json``, which
chapter 11 reads.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import agv
from agv import filters

OURS = {"method": "rk4", "timing": "exact", "variant": "derived", "store": "grid"}
CONTENDERS = {
    "EKF": (filters.ekf, filters.PLAIN),
    "robust EKF": (filters.ekf, filters.ROBUST),
    "default EKF": (filters.ekf, {"components": 9, "gate": 0.999}),
    "UKF": (filters.ukf, filters.PLAIN),
    "robust UKF": (filters.ukf, filters.ROBUST),
}
RESULTS = Path(__file__).parent / "results" / "robust_cost.json"
RATIOS = {
    "robust EKF / EKF": ("robust EKF", "EKF", 2.0),
    "default EKF / EKF": ("default EKF", "EKF", None),
    "robust UKF / UKF": ("robust UKF", "UKF", None),
    "robust UKF / EKF": ("robust UKF", "EKF", None),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    scenario = agv.case_study()
    runs = [
        agv.simulate(scenario, seed, start=start)
        for start in ("prior", "fixed")
        for seed in range(args.seeds)
    ]
    for estimator, settings in CONTENDERS.values():  # warm the generated code
        estimator(runs[0].measurements, scenario, runs[0].x0_estimate, **OURS, **settings)
    load_before = os.getloadavg()
    print(f"load average before: {load_before}")
    times = {name: [] for name in CONTENDERS}  # per (repeat, run)
    names = list(CONTENDERS)
    for repeat in range(args.repeats):
        for index, run in enumerate(runs):
            shift = (repeat + index) % len(names)
            for name in names[shift:] + names[:shift]:
                estimator, settings = CONTENDERS[name]
                clock = time.process_time()
                estimator(run.measurements, scenario, run.x0_estimate, **OURS, **settings)
                times[name].append(time.process_time() - clock)
    load_after = os.getloadavg()
    print(f"load average after: {load_after}")
    for name, seconds in times.items():
        print(f"{name:12s} median {statistics.median(seconds):.3f} s CPU per run")
    medians = {}
    for label, (top, bottom, target) in RATIOS.items():
        ratios = np.array(times[top]) / np.array(times[bottom])
        medians[label] = float(np.median(ratios))
        goal = "" if target is None else f" (target at most {target})"
        print(f"{label:18s} {medians[label]:.2f} [{ratios.min():.2f}, {ratios.max():.2f}]{goal}")
    grid = scenario.grid
    alive = []
    for run in runs:
        result = filters.ekf(run.measurements, scenario, run.x0_estimate, **OURS, **filters.ROBUST)
        alive.append((result.weights > 0).sum(axis=0)[result.grid_events])
    alive = np.mean(alive, axis=0)
    moments = [0.0, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0]
    counts = ", ".join(f"{t:g} s: {alive[np.searchsorted(grid, t)]:.1f}" for t in moments)
    print(f"components of the robust EKF, mean over the runs: {counts}")
    record = {
        "ratios": medians,
        "seconds": {name: statistics.median(seconds) for name, seconds in times.items()},
        "components": {f"{t:g}": float(alive[np.searchsorted(grid, t)]) for t in moments},
        "repeats": args.repeats,
        "runs": len(runs),
        "load_average": [load_before[0], load_after[0]],
        "date": datetime.date.today().isoformat(),
        "machine": platform.machine(),
        "python": platform.python_version(),
    }
    RESULTS.write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
