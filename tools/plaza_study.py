"""The real-vehicle chapter's precomputed study: what the likelihood learns on Plaza1.

Run from the repository root: ``.venv/bin/python tools/plaza_study.py [--out PATH]``.
It fits every range model of :data:`agv.learning.RANGE_MODELS` on Plaza1 by maximising the
EKF's likelihood (:func:`agv.learning.fit`, the turn-rate calibration estimated as states
meanwhile), then maps the log-likelihood over a grid of range scales and common range
biases at the best fit's noise levels, and writes everything, with the versions it was
computed with, to a small JSON file that the chapter reads. Nothing is random. It takes
tens of CPU minutes, which is why the chapter does not do it on every build.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

from agv import filters, learning, plaza
from agv.measurements import Measurements
from agv.unicycle import UnicycleRanges

OUT = Path("notebooks/data/plaza-learning.json")
#: The model each range model nests, whose fit it starts from.
NESTS = {"biases": "bias", "scale and bias": "scale", "scale and biases": "scale and bias"}
#: The likelihood surface's grid: range scales and common biases, m.
SCALES = np.round(np.linspace(1.0, 1.1, 21), 6)
BIASES = np.round(np.linspace(-1.0, 3.0, 17), 6)


def surface(run: plaza.PlazaRun, best: learning.Fit) -> np.ndarray:
    """Log-likelihood over SCALES x BIASES at the noise of ``best``: one batch of biases per
    scale (a common bias ``c`` is the same as ranges ``z - c`` with no bias)."""
    shifted = run.range_values[None] - BIASES[:, None]
    batch = Measurements(run.range_times, run.range_sensors, shifted)
    values = np.empty((SCALES.size, BIASES.size))
    for i, scale in enumerate(SCALES):
        system = UnicycleRanges(run.beacons, float(scale), turn_calibration=best.turn_calibration)
        start = np.broadcast_to(
            plaza.initial_estimate(run, system), (BIASES.size, system.state_size)
        )
        result = filters.ekf(batch, plaza.scenario(run, system, best.noise), start,
                             system=system, store="grid", **filters.PLAIN)  # fmt: skip
        values[i] = result.events.log_likelihood.sum(axis=-1)
        print(f"  scale {scale:.3f}: best bias {BIASES[np.argmax(values[i])]:+.2f} m", flush=True)
    return values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    arguments = parser.parse_args()
    run = plaza.load("Plaza1")
    started = time.process_time()
    found: dict[str, learning.Fit] = {}
    for model in learning.RANGE_MODELS:
        # A larger model starts where the one it nests ended (NESTS), so that it cannot end
        # below it and their likelihood-ratio test compares two optima.
        fit = found[model] = learning.fit(run, model, start=found.get(NESTS.get(model, "")))
        print(f"{model}: log-likelihood {fit.log_likelihood:.1f}, AIC {fit.aic:.1f}, "
              f"{fit.evaluations} filter runs, {fit.cpu_time:.0f} s", flush=True)  # fmt: skip
    fits = {model: fit.to_dict() for model, fit in found.items()}
    grid = surface(run, found["scale"])
    # A diagnosis, not an input of the chapter's verdicts: what Plaza2's own likelihood
    # would learn, to say why Plaza1's values do or do not carry over.
    held_out = learning.fit(plaza.load("Plaza2"), "scale", start=found["scale"]).to_dict()
    study = {
        "what": "maximum-likelihood fits of the range models on Plaza1, and the likelihood "
        "surface over range scale and common bias at the scale model's noise",
        "script": "tools/plaza_study.py",
        "versions": {name: version(name) for name in ("agv", "numpy", "scipy", "gtsam")}
        | {"python": platform.python_version()},
        "cpu_time": time.process_time() - started,
        "run": run.name,
        "fits": fits,
        "plaza2_own_fit": held_out,
        "surface": {
            "scales": SCALES.tolist(),
            "biases": BIASES.tolist(),
            "log_likelihood": grid.tolist(),
        },
    }
    arguments.out.parent.mkdir(parents=True, exist_ok=True)
    arguments.out.write_text(json.dumps(study, indent=1) + "\n")
    print(f"wrote {arguments.out} ({study['cpu_time']:.0f} s CPU)")


if __name__ == "__main__":
    main()
