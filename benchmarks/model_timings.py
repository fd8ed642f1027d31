"""Time the start-up costs of the package, each in a fresh Python process.

Run from the repository root: ``.venv/bin/python benchmarks/model_timings.py [--repeats N]``.
Each measurement starts a new interpreter (so nothing is cached from an earlier one),
times one step inside it with ``time.perf_counter`` and reports the median over the
repeats (5 by default):

* ``import agv`` and ``import agv.model``;
* ``agv.symbolic.derive()``, the symbolic derivation, after ``import agv.symbolic``;
* the first numeric call, ``agv.model.continuous_dynamics`` on one state, which pays for
  the derivation and for ``sympy.lambdify``; timed alone and together with its import.

The issue's targets: ``import agv`` under 1.5 s, the first numeric call under 5 s.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

#: name -> (set-up code, timed code); each runs in its own fresh interpreter.
CASES = {
    "import agv": ("", "import agv"),
    "import agv.model": ("", "import agv.model"),
    "derive()": ("import agv.symbolic", "agv.symbolic.derive()"),
    "first continuous_dynamics call": (
        "import numpy as np; import agv.model",
        "agv.model.continuous_dynamics(np.zeros(6), np.zeros(2))",
    ),
    "import agv.model + first call": (
        "import numpy as np",
        "import agv.model; agv.model.continuous_dynamics(np.zeros(6), np.zeros(2))",
    ),
}
LIMITS = {"import agv": 1.5, "first continuous_dynamics call": 5.0}


def time_in_fresh_process(setup: str, timed: str) -> float:
    """Seconds that ``timed`` takes in a new interpreter, after ``setup``."""
    script = (
        f"import time\n{setup}\nstart = time.perf_counter()\n{timed}\n"
        "print(time.perf_counter() - start)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    return float(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    for name, (setup, timed) in CASES.items():
        times = [time_in_fresh_process(setup, timed) for _ in range(args.repeats)]
        limit = LIMITS.get(name)
        verdict = (
            ""
            if limit is None
            else f"  (target < {limit:g} s: {'met' if max(times) < limit else 'MISSED'})"
        )
        print(
            f"{name:32s} median {statistics.median(times):6.3f} s, "
            f"range {min(times):.3f}-{max(times):.3f} s over {args.repeats}{verdict}",
            flush=True,
        )


if __name__ == "__main__":
    main()
