"""Time the package's filters against filterpy, side by side in one process.

Run from the repository root: ``.venv/bin/python benchmarks/filter_speed.py``, options
``--repeats N`` (7), ``--seed S`` (0), ``--batch R`` (100 runs; 0 skips the batch),
``--profile NAME`` (cProfile one contender instead, NAME as in the table).

One case-study run, RK4, exact timing (the 901 events of
:func:`agv.filters.build_timeline`), no innovation gate, and these contenders, all given
the same events, the eight-state augmented vector and the same stacked updates
(``benchmarks/peers.py``):

* ``ekf``: :func:`agv.filters.ekf`;
* ``filterpy-ekf``: filterpy's ``ExtendedKalmanFilter`` with the package's public
  ``discrete_step``, ``step_jacobians``, ``measure`` and ``measurement_jacobian``
  (machinery; target: ``ekf`` / it <= 1.0);
* ``filterpy-ekf-hand``: the same with the equations of motion typed out in plain numpy
  and forward-difference Jacobians, as a filterpy user would write them (end to end;
  target <= 1.0);
* ``build_timeline``: the events and the peers' steps made from them, which every
  contender pays for (the package's filters build the timeline inside the call, the
  peers' calls build it too);
* ``ukf``: :func:`agv.filters.ukf`, if the package has it;
* ``filterpy-ukf``: filterpy's ``UnscentedKalmanFilter`` with ``MerweScaledSigmaPoints``
  (8, alpha=1, beta=2, kappa=0), ``discrete_step`` called per sigma point
  (target: ``ukf`` / it <= 0.25);
* ``ekf-batch``, ``ukf-batch``: the package's filters on a batch of ``--batch`` runs
  (seeds ``S`` to ``S + R - 1``, simulated together by
  :func:`agv.simulation.simulate_batch`; target: batch / one run <= 10).

Before timing, the script checks that the contenders compute the same thing: the typed
model against :mod:`agv.model` (1e-12), and each peer's estimate against the package's.
The machine is shared, so the repeats are interleaved (each repeat runs every contender
once, in a rotating order) and each ratio is the median over the repeats of the ratio
within a repeat; the load average is printed before and after. Both the wall-clock time
and the CPU time of the process are reported: on a loaded machine the CPU time leaves out
the waits for a core, which the wall-clock time counts.
"""

from __future__ import annotations

import argparse
import cProfile
import datetime
import json
import os
import platform
import pstats
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import peers

import agv
from agv import filters
from agv.simulation import simulate_batch

#: ratio name -> (numerator, denominator, target).
RATIOS = {
    "machinery EKF: ekf / filterpy-ekf": ("ekf", "filterpy-ekf", 1.0),
    "end to end EKF: ekf / filterpy-ekf-hand": ("ekf", "filterpy-ekf-hand", 1.0),
    "machinery UKF: ukf / filterpy-ukf": ("ukf", "filterpy-ukf", 0.25),
    "batch EKF: ekf-batch / ekf": ("ekf-batch", "ekf", 10.0),
    "batch UKF: ukf-batch / ukf": ("ukf-batch", "ukf", 10.0),
}
#: The ratios' names in the results file that the comparison chapter reads.
RESULT_KEYS = dict(
    zip(
        RATIOS,
        (
            "ekf_machinery",
            "ekf_end_to_end",
            "ukf_machinery",
            "batch_100_over_1_ekf",
            "batch_100_over_1_ukf",
        ),
        strict=True,
    )
)
RESULTS = Path(__file__).parent / "results" / "filters_speed.json"


def contenders(seed: int, batch: int) -> dict[str, Callable[[], object]]:
    """The timed calls, after checking that they agree; see the module's docstring."""
    scenario = agv.case_study()
    run = agv.simulate(scenario, seed)
    measurements, x0 = run.measurements, run.x0_estimate
    timeline = filters.build_timeline(scenario, measurements, "exact")
    P0, Q = scenario.P0, scenario.input_noise_cov
    package = peers.package_model(scenario.params, "rk4")
    hand = peers.hand_model(scenario.params, "rk4")
    ukf = getattr(filters, "ukf", None)
    print(f"case study, seed {seed}: {len(timeline.events)} events, {len(measurements)} samples")

    error = peers.hand_model_error(scenario.params)
    print(f"typed model against agv.model: largest relative difference {error:.1e}")
    if error > 1e-12:
        raise SystemExit("the typed model is not the package's: fix it before timing")

    def schedule() -> list[peers.Step]:
        # The peers start from the measurements too: they pay for the same timeline.
        return peers.steps_from_timeline(
            filters.build_timeline(scenario, measurements, "exact"), measurements.values
        )

    calls: dict[str, Callable[[], object]] = {
        "build_timeline": schedule,
        "ekf": lambda: filters.ekf(measurements, scenario, x0, gate=None, components=1),
        "filterpy-ekf": lambda: peers.filterpy_ekf(schedule(), x0, P0, Q, package, augmented=True),
        "filterpy-ekf-hand": lambda: peers.filterpy_ekf(
            schedule(), x0, P0, Q, hand, augmented=True
        ),
    }
    if ukf is not None:
        calls["ukf"] = lambda: ukf(measurements, scenario, x0, gate=None, components=1)
        calls["filterpy-ukf"] = lambda: peers.filterpy_ukf(schedule(), x0, P0, Q, package)
    for ours, peer in (
        ("ekf", "filterpy-ekf"),
        ("ekf", "filterpy-ekf-hand"),
        ("ukf", "filterpy-ukf"),
    ):
        if ours in calls:
            result = calls[ours]()
            means, covariances = calls[peer]()
            print(
                f"{peer:>18s} against {ours}: states differ by at most "
                f"{np.abs(result.events.filtered_mean - means).max():.1e}, covariances by "
                f"{np.abs(result.events.filtered_cov - covariances).max():.1e} "
                f"(largest entry {np.abs(covariances).max():.1e})"
            )
    if batch:
        started = time.perf_counter()
        runs = simulate_batch(scenario, range(seed, seed + batch), progress=False)
        print(f"simulated a batch of {batch} runs in {time.perf_counter() - started:.0f} s")
        stacked, starts = runs.measurements, runs.x0_estimate
        calls["ekf-batch"] = lambda: filters.ekf(stacked, scenario, starts, gate=None, components=1)
        if ukf is not None:
            calls["ukf-batch"] = lambda: ukf(stacked, scenario, starts, gate=None, components=1)
        alone = filters.ekf(stacked.run(0), scenario, starts[0], gate=None, components=1)
        print(
            "ekf-batch, run 0, against that run alone: states differ by at most "
            f"{np.abs(calls['ekf-batch']().x[0] - alone.x).max():.1e}"
        )
    return calls


def timed(call: Callable[[], object]) -> tuple[float, float]:
    """Wall-clock and CPU seconds (this process) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def median_ratios(times: dict[str, list[float]]) -> dict[str, float]:
    """The median, over the repeats, of each ratio within a repeat."""
    return {
        label: statistics.median(a / b for a, b in zip(times[top], times[bottom], strict=True))
        for label, (top, bottom, _) in RATIOS.items()
        if top in times and bottom in times
    }


def write_results(cpu: dict[str, list[float]], repeats: int) -> None:
    """The CPU-time ratios, with when and where they were measured, for the book."""
    ratios = median_ratios(cpu)
    processor = next(
        (line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
         if line.startswith("model name")),
        platform.processor(),
    )  # fmt: skip
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "date": datetime.date.today().isoformat(),
                "machine": f"{os.cpu_count()} cores, {processor}, "
                f"Python {platform.python_version()}",
                "repeats": repeats,
                "clock": "CPU time of the process (time.process_time), median ratio of repeats",
                "ratios": {RESULT_KEYS[label]: round(value, 3) for label, value in ratios.items()},
            },
            indent=2,
        )
        + "\n"
    )
    print(f"wrote {RESULTS}")


def report(times: dict[str, list[float]], kind: str) -> None:
    """Medians of the times, and of the ratios within each repeat, against the targets."""
    print(f"\n{kind} seconds per call")
    for name, values in times.items():
        print(
            f"  {name:18s} median {statistics.median(values):7.3f}  "
            f"range {min(values):.3f}-{max(values):.3f}"
        )
    print(f"{kind} ratios (median of the ratio within each repeat)")
    for label, (top, bottom, target) in RATIOS.items():
        if top not in times or bottom not in times:
            print(f"  {label:42s} not measured")
            continue
        ratios = [a / b for a, b in zip(times[top], times[bottom], strict=True)]
        median = statistics.median(ratios)
        verdict = "met" if median <= target else f"MISSED by {median / target:.2f}x"
        print(
            f"  {label:42s} {median:6.3f}  range {min(ratios):.3f}-{max(ratios):.3f}  "
            f"(target <= {target:g}: {verdict})"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--batch", type=int, default=100)
    parser.add_argument("--profile", default=None)
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    calls = contenders(args.seed, args.batch)
    for call in calls.values():  # warm-up: code generation, caches
        call()
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(calls[args.profile])
        pstats.Stats(profile).sort_stats("tottime").print_stats(25)
        return

    names = list(calls)
    wall: dict[str, list[float]] = {name: [] for name in names}
    cpu: dict[str, list[float]] = {name: [] for name in names}
    for repeat in range(args.repeats):
        shift = repeat % len(names)
        for name in names[shift:] + names[:shift]:
            seconds, processor = timed(calls[name])
            wall[name].append(seconds)
            cpu[name].append(processor)
    print(f"\n{args.repeats} interleaved repeats")
    report(wall, "wall-clock")
    report(cpu, "CPU (time.process_time)")
    write_results(cpu, args.repeats)
    print(f"\nload average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
