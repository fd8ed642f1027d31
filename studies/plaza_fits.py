"""The real-vehicle chapter's fits: noise and range calibration learnt by the EKF's likelihood.

Each run of this study is one maximum-likelihood fit by :func:`agv.learning.fit` (the
filter with one Gaussian and no gate, the turn-rate calibration estimated as states
meanwhile): four range models of :data:`agv.learning.RANGE_MODELS` on Plaza1 (a scale,
a scale and one bias, one bias, a bias per beacon; a scale with a bias per beacon, the
costliest fit, is left out: the scale's one bias already tests whether an offset is
needed beside it), and the scale model on Plaza2, which is a diagnosis of what carries
over from one run to the other, not an input of the chapter's verdicts. A model that
nests a smaller one starts where the smaller one's fit ended (:data:`FITS`), so that
their likelihood-ratio test compares two optima; :func:`compute` fits a run's
predecessors too, so that any run can be computed alone, and runs 0-2 and 3-4 are the
two chunks that ``make study WORKERS=2`` computes side by side. Nothing is random: the
seed is unused.

A fit costs 5 to 25 CPU minutes, too long to repeat in a test, so :func:`check` does not
recompute a run: it recomputes the log-likelihood at two stored optima (Plaza1's scale
model, Plaza2's own fit), one filter run each, and compares it with the stored one to a
relative 1e-9, which covers the round-off of another machine's ``exp`` and ``sin`` over a
sum of a few thousand terms and nothing more.
"""

import numpy as np

from agv import learning, plaza

#: Per run: the Plaza run, the range model, and the run whose fit it starts from (None:
#: agv.learning.START).
FITS = (
    ("Plaza1", "scale", None),
    ("Plaza1", "scale and bias", 0),
    ("Plaza2", "scale", None),
    ("Plaza1", "bias", None),
    ("Plaza1", "biases", 3),
)
#: The order of the range biases' columns: the beacons' sensor names, the same on both runs.
SENSORS = ("range_0", "range_1", "range_5", "range_6")
#: The runs whose stored optimum check() evaluates again.
CHECKED = (0, 2)
RTOL = 1e-9

META = {
    "description": "maximum-likelihood fits of the range models' noise and calibration on "
    "Plaza1, and of the scale model on Plaza2 (chapter 12)",
    "runs": len(FITS),
    "seed": 0,
    "chunk": 3,
    "fits": [list(fit) for fit in FITS],
    "sensors": list(SENSORS),
    "turn_calibration": "bias and scale",
}


def compute(run_indices):
    runs, found = {}, {}

    def fitted(index):
        if index not in found:
            name, model, start = FITS[index]
            run = runs.setdefault(name, plaza.load(name))
            origin = None if start is None else fitted(start)
            found[index] = learning.fit(run, model, start=origin)
        return found[index]

    fits = [fitted(index) for index in run_indices]
    return {
        "range_std": [fit.noise.range_std for fit in fits],
        "speed_density": [fit.noise.speed_density for fit in fits],
        "turn_density": [fit.noise.turn_density for fit in fits],
        "range_scale": [fit.range_scale for fit in fits],
        "range_biases": [[fit.range_biases[name] for name in SENSORS] for fit in fits],
        "log_likelihood": [fit.log_likelihood for fit in fits],
        "parameters": [fit.parameters for fit in fits],
        "evaluations": [fit.evaluations for fit in fits],
        "fit_cpu_seconds": [fit.cpu_time for fit in fits],
    }


def stored_fit(study, index):
    """Run ``index`` of the stored study as a :class:`agv.learning.Fit`."""
    name, model, _ = FITS[index]
    return learning.Fit(
        run=name,
        range_model=model,
        turn_calibration=META["turn_calibration"],
        noise=plaza.Noise(*(float(study[key][index]) for key in learning.NOISE_NAMES)),
        range_scale=float(study["range_scale"][index]),
        range_biases=dict(zip(SENSORS, map(float, study["range_biases"][index]), strict=True)),
        log_likelihood=float(study["log_likelihood"][index]),
        parameters=int(study["parameters"][index]),
        evaluations=int(study["evaluations"][index]),
        cpu_time=float(study["fit_cpu_seconds"][index]),
    )


def check(study):
    problems = []
    for index in CHECKED:
        fit = stored_fit(study, index)
        run = plaza.load(fit.run)
        value = learning.log_likelihood(run, fit.system(run.beacons), fit.noise)
        if not np.isclose(value, fit.log_likelihood, rtol=RTOL, atol=0.0):
            problems.append(
                f"run {index}: log-likelihood at the stored optimum is {value!r}, "
                f"stored {fit.log_likelihood!r}"
            )
    return problems
