"""Monte Carlo speed: 1000 runs of truth, EKF, RTS and UKF, ours beside a filterpy user's loop.

Ours is one call, :func:`agv.montecarlo.monte_carlo`: the runs are simulated and filtered
as batches (one stacked ``solve_ivp`` per piece for the truth, the filters vectorised over
runs), in chunks spread over worker processes. A filterpy user would loop over the runs:
``solve_ivp`` per run (:func:`agv.simulate`), filterpy's ``ExtendedKalmanFilter`` given
the package's model on the same exact-timing events, filterpy's ``rts_smoother`` on its
output (a linear smoother: what filterpy offers), and its ``UnscentedKalmanFilter``. That
loop is timed on a sample of runs and scaled to the same number of runs. RK4 steps, exact
timing, one Gaussian, no gate, for all.

Run from the repository root::

    .venv/bin/python benchmarks/monte_carlo.py                 # 1000 runs, 2 workers
    .venv/bin/python benchmarks/monte_carlo.py --runs 500 --workers 1 --sample 3
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np
import peers
from filterpy.kalman import rts_smoother

import agv
from agv import montecarlo
from agv.filters import build_timeline

PLAIN = {"method": "rk4", "timing": "exact", "components": 1, "gate": None}
CONFIGURATIONS = {
    "EKF": montecarlo.Configuration("ekf", PLAIN),
    "RTS": montecarlo.Configuration("ekf", PLAIN, smooth=True),
    "UKF": montecarlo.Configuration("ukf", PLAIN),
}


def filterpy_run(scenario: agv.Scenario, seed: int) -> None:
    """One run the way a filterpy user would do it: truth, EKF, RTS, UKF."""
    run = agv.simulate(scenario, seed)
    steps = peers.steps_from_timeline(
        build_timeline(scenario, run.measurements, "exact"), run.measurements.values
    )
    model = peers.package_model(scenario.params, "rk4")
    Q = scenario.input_noise_cov
    means, covariances, jacobians, noises = peers.filterpy_ekf(
        steps, run.x0_estimate, scenario.P0, Q, model, augmented=True, transitions=True
    )
    rts_smoother(means, covariances, jacobians[1:], noises[1:])
    peers.filterpy_ukf(steps, run.x0_estimate, scenario.P0, Q, model)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--chunk", type=int, default=250)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sample", type=int, default=5, help="filterpy runs timed")
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    scenario = agv.case_study()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    # Warm up: code generation (kept on disk for the workers) and first calls.
    montecarlo.monte_carlo(scenario, CONFIGURATIONS, 2, 0, chunk=2, progress=False)
    filterpy_run(scenario, 0)

    wall, cpu = time.perf_counter(), time.process_time()
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    result = montecarlo.monte_carlo(
        scenario, CONFIGURATIONS, args.runs, args.seed, chunk=args.chunk,
        workers=args.workers, progress=False,
    )  # fmt: skip
    ours = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    ours_cpu = time.process_time() - cpu + (after.ru_utime - children.ru_utime)
    parent = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    worker = after.ru_maxrss / 1024
    workers = min(args.workers, -(-args.runs // args.chunk))
    print(
        f"ours: {args.runs} runs in {ours:.1f} s wall, {ours_cpu:.1f} s CPU "
        f"({args.workers} workers, chunks of {args.chunk}); peak memory: this process "
        f"{parent:.0f} MiB, largest worker {worker:.0f} MiB, at most "
        f"{parent + workers * worker:.0f} MiB together"
    )
    print("  CPU per run, s: truth", f"{result.truth_seconds:.4f}", {
        name: round(value, 4) for name, value in result.seconds.items()
    })  # fmt: skip

    wall = time.perf_counter()
    for seed in range(1, args.sample + 1):
        filterpy_run(scenario, seed)
    per_run = (time.perf_counter() - wall) / args.sample
    scaled = per_run * args.runs
    print(
        f"filterpy loop: {per_run:.2f} s a run over {args.sample} runs, scaled to "
        f"{args.runs} runs {scaled:.0f} s (one process)"
    )
    print(f"ratio ours / filterpy loop: {ours / scaled:.4f} (wall clock)")
    lower, upper = result.nees_band()
    late = np.mean(result.average_nees("EKF")[result.t > 10])
    print(f"check: the EKF's averaged NEES after 10 s {late:.2f} (band {lower:.2f}-{upper:.2f})")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
