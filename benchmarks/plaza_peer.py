"""The book's smoothers beside GTSAM's batch solution on the Plaza runs, in one process.

Run from the repository root: ``.venv/bin/python benchmarks/plaza_peer.py [--repeats 5]``.
Both runs, with what the likelihood learnt on Plaza1 (the stored study ``plaza_fits``, its
range scale model) applied unchanged:

* the EKF and its RTS smoother, the UKF and its unscented RTS smoother (one Gaussian, no
  gate: the model the factor graph also has), with the turn-rate calibration as states;
* GTSAM's Levenberg-Marquardt (:func:`agv.factor_graph.batch_solution`) on the same model,
  the turn-rate calibration fixed at the smoother's estimate, started from the RTS path and
  from dead reckoning.

It prints each estimator's position RMSE against the ground truth and its CPU time (the
median over the repeats, interleaved), and the ratios to GTSAM's: RMSE, and time with the
graph's construction and without it.
"""

from __future__ import annotations

import argparse
import statistics
import time

from agv import filters, learning, plaza, studies
from agv.unicycle import UnicycleRanges


def timed(function):
    start = time.process_time()
    value = function()
    return value, time.process_time() - start


def one_repeat(run: plaza.PlazaRun, learnt: learning.Fit) -> dict[str, tuple[float, float]]:
    noise = learnt.noise
    system = learnt.system(run.beacons)
    scenario = plaza.scenario(run, system, noise)
    ranges = plaza.measurements(run)
    x0 = plaza.initial_estimate(run, system)
    out = {}
    for name, forward, backward in (
        ("EKF", filters.ekf, filters.rts),
        ("UKF", filters.ukf, filters.urts),
    ):
        result, seconds = timed(
            lambda f=forward: f(ranges, scenario, x0, system=system, **filters.PLAIN)
        )
        smoothed, more = timed(lambda b=backward, r=result: b(r))
        out[name] = (plaza.position_rmse(run, result.t, result.x), seconds)
        out["RTS" if name == "EKF" else "URTS"] = (
            plaza.position_rmse(run, smoothed.t, smoothed.x),
            seconds + more,
        )
        if name == "EKF":
            path, turn = smoothed.x[:, :3], smoothed.x[-1, 3:]
    known = UnicycleRanges(
        run.beacons, learnt.range_scale, turn_bias=float(turn[0]), turn_scale=float(turn[1])
    )
    for start_name, start in (
        ("GTSAM", path),
        ("GTSAM from dead reckoning", plaza.dead_reckoning(run, known)),
    ):
        solution, seconds = timed(lambda s=start: plaza.batch_solution(run, known, noise, s))
        out[start_name] = (plaza.position_rmse(run, solution.t, solution.x), seconds)
        out[start_name + " (optimise only)"] = (out[start_name][0], solution.cpu_time)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    arguments = parser.parse_args()
    learnt = studies.load_script("plaza_fits").stored_fit(studies.load("plaza_fits"), 0)
    runs = [plaza.load(name) for name in plaza.RUNS]
    one_repeat(runs[1], learnt)  # warm-up: imports, caches
    records = {run.name: [] for run in runs}
    for _ in range(arguments.repeats):
        for run in runs:
            records[run.name].append(one_repeat(run, learnt))
    for run in runs:
        repeats = arguments.repeats
        print(f"\n{run.name}: position RMSE, m; CPU s (median of {repeats}); ratios to GTSAM")
        first = records[run.name][0]
        reference_rmse = first["GTSAM"][0]
        reference_cpu = statistics.median(r["GTSAM"][1] for r in records[run.name])
        for name in first:
            cpu = statistics.median(r[name][1] for r in records[run.name])
            rmse = first[name][0]
            print(f"  {name:36s} {rmse:.3f}  {cpu:6.2f}  RMSE x{rmse / reference_rmse:.3f}"
                  f"  CPU x{cpu / reference_cpu:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
