"""Speed of the EKF linearised at the truth: 500 case-study runs, against the 5 s target.

The truths are simulated once (``simulate_many(..., start="prior")``, not timed); then
:func:`agv.bound.linearised_at_truth` runs the covariance-form recursion along all of them at
once (RK4 Jacobians, exact timing, information average), ``--repeats`` times. The machine
may be shared: the script reports CPU time (``time.process_time``, this process) beside
the wall time of each repeat, and the best of the repeats with its ratio to the target.

Run from the repository root::

    .venv/bin/python benchmarks/bound.py                # 500 runs, 5 repeats
    .venv/bin/python benchmarks/bound.py --runs 1000 --repeats 3
"""

from __future__ import annotations

import argparse
import os
import time

import agv
from agv.bound import linearised_at_truth

TARGET = 5.0  # s, issue 7 point 6: the recursion over 500 runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    options = parser.parse_args()
    scenario = agv.case_study()
    truths = agv.simulate_many(scenario, options.runs, options.seed, start="prior", progress=False)
    linearised_at_truth(agv.simulate_many(scenario, 2, 1, start="prior", progress=False))  # warm-up
    cpu, wall = [], []
    for _ in range(options.repeats):
        clock, started = time.process_time(), time.perf_counter()
        linearised_at_truth(truths)
        cpu.append(time.process_time() - clock)
        wall.append(time.perf_counter() - started)
    print(
        f"linearised at the truth over {options.runs} runs, {options.repeats} repeats, "
        f"load {os.getloadavg()}"
    )
    print("CPU s: " + ", ".join(f"{value:.2f}" for value in cpu))
    print("wall s: " + ", ".join(f"{value:.2f}" for value in wall))
    best = min(cpu)
    ratio = best / TARGET
    print(f"best CPU {best:.2f} s (wall {min(wall):.2f} s), {ratio:.2f} of the {TARGET:g} s target")


if __name__ == "__main__":
    main()
