"""Noise levels and calibrations learnt from data, by maximising the filter's likelihood.

A Kalman filter's innovations are, under its model, independent Gaussians with the
covariances it computes, so the likelihood of a whole run factorises into their densities
(the prediction-error decomposition, Schweppe 1965):

    log p(z_1:N | params) = sum_k log N(z~_k; 0, S_k),

which the filters already return per event (``events.log_likelihood``). For an extended
Kalman filter the sum is an approximation (its innovations are only approximately
Gaussian), and the standard one. Maximising it over the noise levels and the calibration
with ``scipy.optimize`` learns them from the ranges and the odometry alone, with no ground
truth. The filter runs with one Gaussian and no gate: a gated likelihood leaves out the
samples it rejects, and a likelihood over other samples is not comparable.

Which calibration the ranges need, the likelihood decides as well: the models of
:data:`RANGE_MODELS` nest (one bias in the biases, the scale in the scale with a bias),
and a likelihood-ratio test or Akaike's criterion compares them.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy.optimize import minimize
from scipy.stats import chi2

from agv import filters
from agv.plaza import Noise, PlazaRun, initial_estimate, measurements, scenario
from agv.unicycle import TurnCalibration, UnicycleRanges

#: The range calibrations the likelihood chooses among, and which parameters each frees.
RANGE_MODELS = MappingProxyType(
    {
        "bias": (False, "one"),
        "biases": (False, "each"),
        "scale": (True, "none"),
        "scale and bias": (True, "one"),
        "scale and biases": (True, "each"),
    }
)
#: Where every fit starts, whatever the run: a range noise of 1 m, odometry noise densities
#: of 0.01 m^2/s and 1e-4 rad^2/s, an exact scale and no bias.
START = {"range_std": 1.0, "speed_density": 1e-2, "turn_density": 1e-4, "scale": 1.0}
#: The noise levels a fit frees (as their logarithms), in the order of :class:`agv.plaza.Noise`.
NOISE_NAMES = ("range_std", "speed_density", "turn_density")
#: The optimiser stops when an iteration improves the log-likelihood by less than this
#: fraction of it (3e-7 on a run's 3000). Not looser: the turn rate's noise density is a
#: flat direction (the ranges see it only through a slow drift of the heading), along
#: which the likelihood climbs by many small steps; with 1e-6 (3e-3 per step) Plaza1's
#: scale fit stopped at least 27 log-units below its maximum, where halving the turn
#: density still gained 9.
TOLERANCE = 1e-10


@dataclass(frozen=True)
class Fit:
    """A maximum-likelihood fit of one range model on one run.

    Attributes
    ----------
    run : str
    range_model : str
    turn_calibration : str
        The turn-rate states the filter estimated during the fit.
    noise : Noise
    range_scale : float
    range_biases : mapping of str to float
        Per range sensor, m.
    log_likelihood : float
    parameters : int
        How many were fitted.
    evaluations : int
        Filter runs the optimiser made.
    cpu_time : float
        Their CPU time, s.
    """

    run: str
    range_model: str
    turn_calibration: str
    noise: Noise
    range_scale: float
    range_biases: Mapping[str, float] = field(default_factory=dict)
    log_likelihood: float = np.nan
    parameters: int = 0
    evaluations: int = 0
    cpu_time: float = 0.0

    @property
    def aic(self) -> float:
        """Akaike's information criterion, ``2 p - 2 log L``: lower is better."""
        return 2 * self.parameters - 2 * self.log_likelihood

    def system(self, beacons: Mapping[str, tuple[float, float]], **options) -> UnicycleRanges:
        """The model with this fit's calibration as known numbers (``options`` go to
        :class:`UnicycleRanges`, the turn calibration's by default)."""
        options = {"turn_calibration": self.turn_calibration, **options}
        return UnicycleRanges(beacons, self.range_scale, dict(self.range_biases), **options)


def log_likelihood(
    run: PlazaRun, system: UnicycleRanges, noise: Noise, *, filter=filters.ekf
) -> float:
    """The filter's log-likelihood of the run's ranges, one Gaussian and no gate."""
    result = filter(
        measurements(run),
        scenario(run, system, noise),
        initial_estimate(run, system),
        system=system,
        store="grid",
        **filters.PLAIN,
    )
    return float(np.sum(result.events.log_likelihood))


def _unpack(theta: np.ndarray, run: PlazaRun, range_model: str):
    scaled, biases = RANGE_MODELS[range_model]
    noise = Noise(*np.exp(theta[:3]))
    rest = list(theta[3:])
    scale = rest.pop(0) if scaled else 1.0
    names = run.sensor_names
    if biases == "one":
        offsets = dict.fromkeys(names, rest.pop(0))
    elif biases == "each":
        offsets = dict(zip(names, rest, strict=True))
    else:
        offsets = dict.fromkeys(names, 0.0)
    return noise, float(scale), {name: float(value) for name, value in offsets.items()}


def fit(
    run: PlazaRun,
    range_model: str,
    *,
    turn_calibration: TurnCalibration = "bias and scale",
    start: Fit | None = None,
    max_iterations: int = 200,
) -> Fit:
    """The noise levels and the range calibration that maximise the EKF's likelihood.

    Parameters
    ----------
    run : PlazaRun
    range_model : str
        One of :data:`RANGE_MODELS`.
    turn_calibration : str
        The turn-rate states the filter estimates meanwhile (with their priors,
        :data:`agv.plaza.CALIBRATION_STD`); they are not parameters of the fit.
    start : Fit, optional
        Where to start: a smaller model's fit, for a model that nests it (its noise, scale
        and the mean of its biases), so that the larger fit starts where the smaller one
        ended and cannot end below it; :data:`START` by default.
    max_iterations : int
        Of L-BFGS-B.

    Returns
    -------
    Fit
    """
    if range_model not in RANGE_MODELS:
        raise ValueError(f"range_model must be one of {tuple(RANGE_MODELS)}, got {range_model!r}")
    scaled, biases = RANGE_MODELS[range_model]
    if start is None:
        noise, scale, bias = Noise(*(START[name] for name in NOISE_NAMES)), START["scale"], {}
    else:
        noise, scale, bias = start.noise, start.range_scale, dict(start.range_biases)
    offsets = [bias.get(name, 0.0) for name in run.sensor_names]
    initial = [np.log(getattr(noise, name)) for name in NOISE_NAMES] + [scale] * scaled
    initial += {"none": [], "one": [float(np.mean(offsets))], "each": offsets}[biases]
    evaluations = [0]

    def negative(theta: np.ndarray) -> float:
        evaluations[0] += 1
        noise, scale, offsets = _unpack(theta, run, range_model)
        model = UnicycleRanges(run.beacons, scale, offsets, turn_calibration=turn_calibration)
        return -log_likelihood(run, model, noise)

    begin = time.process_time()
    outcome = minimize(
        negative,
        np.array(initial),
        method="L-BFGS-B",
        # Central differences (with scipy's relative step), not forward ones: a forward
        # difference of step h errs by about h f''/2 in a component, and along the range
        # scale the log-likelihood's curvature is about 1e7, an error of about 50 per unit
        # scale at h = 1e-5. At a nested model's start (the smaller model's optimum, where
        # the true gradient is small and points along the ridge of scale and bias) that
        # error chose the first step, the line search found no ascent along it, and
        # Plaza1's scale-and-bias fit ended where it started, 0.6 log-units below a point
        # of its ridge found by hand (a bias of 4 cm with the scale refitted).
        jac="3-point",
        options={"ftol": TOLERANCE, "maxiter": int(max_iterations)},
    )
    noise, scale, offsets = _unpack(outcome.x, run, range_model)
    return Fit(
        run=run.name,
        range_model=range_model,
        turn_calibration=turn_calibration,
        noise=noise,
        range_scale=scale,
        range_biases=offsets,
        log_likelihood=-float(outcome.fun),
        parameters=len(initial),
        evaluations=evaluations[0],
        cpu_time=time.process_time() - begin,
    )


def likelihood_ratio_test(smaller: Fit, larger: Fit) -> tuple[float, int, float]:
    """Wilks's test of a model nested in a larger one: the statistic ``2 (log L_1 -
    log L_0)``, its degrees of freedom and its p-value (chi-square, for large samples)."""
    statistic = 2.0 * (larger.log_likelihood - smaller.log_likelihood)
    dof = larger.parameters - smaller.parameters
    if dof < 1:
        raise ValueError("larger must have more parameters than smaller")
    return statistic, dof, float(chi2.sf(statistic, dof))
