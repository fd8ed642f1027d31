"""Time one simulated run of the report's case study.

Run from the repository root: ``python benchmarks/simulate.py [--repeats N] [--seed S]``.
Prints the median wall-clock time of ``simulate(case_study(), seed)`` over the repeats,
after one warm-up run that also pays for deriving and compiling the model.
"""

from __future__ import annotations

import argparse
import statistics
import time

from agv.scenario import case_study
from agv.simulation import ATOL, INTEGRATOR, RTOL, simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    scenario = case_study()
    start = time.perf_counter()
    simulate(scenario, args.seed)
    print(f"first run (with model set-up): {time.perf_counter() - start:.2f} s")
    durations = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        simulate(scenario, args.seed)
        durations.append(time.perf_counter() - start)
    print(
        f"simulate(case_study(), {args.seed}) with {INTEGRATOR}, rtol={RTOL:g}, atol={ATOL:g}: "
        f"median {statistics.median(durations):.2f} s over {args.repeats} runs"
    )


if __name__ == "__main__":
    main()
