"""Learning by the filter's likelihood, on a simulated run whose noise and bias are known."""

from types import MappingProxyType

import numpy as np
import pytest

from agv import learning, plaza
from agv.unicycle import UnicycleRanges

BEACONS = MappingProxyType(
    {"range_0": (-20.0, 5.0), "range_1": (15.0, -10.0), "range_5": (5.0, 25.0)}
)
TRUE_NOISE = plaza.Noise(range_std=0.3, speed_density=2e-3, turn_density=1e-4)
TRUE_SCALE = 1.05


def simulated_run(seed=0, steps=150, h=0.2):
    """A unicycle driven by odometry whose errors are the model's: white rate errors held
    over each interval, ranges scaled by TRUE_SCALE with TRUE_NOISE's noise."""
    rng = np.random.default_rng(seed)
    model = UnicycleRanges(BEACONS)
    grid = np.round(np.arange(steps + 1) * h, 12)
    reported = np.c_[np.full(steps, 1.2), 0.3 * np.sin(grid[:-1] / 4.0)]
    Q = TRUE_NOISE.input_noise_cov(h)
    applied = reported + rng.multivariate_normal(np.zeros(2), Q, size=steps)
    start = np.array([[0.0, 0.0, 0.5]])
    times = np.sort(rng.uniform(0.01, grid[-1] - 0.01, size=steps // 2))
    sensors = np.array(list(BEACONS))[rng.integers(0, 3, size=times.size)]
    path, values = [start], np.empty(times.size)
    for k in range(steps):
        inside = np.flatnonzero((times >= grid[k]) & (times < grid[k + 1]))
        for j in inside:
            where = model.flow(path[-1], applied[k][None], times[j] - grid[k])
            values[j] = TRUE_SCALE * model.measure(where, (sensors[j],))[0, 0]
        path.append(model.flow(path[-1], applied[k][None], h))
    values += rng.normal(0.0, TRUE_NOISE.range_std, size=values.size)
    truth = np.concatenate(path)
    return plaza.PlazaRun(
        name="simulated", start=0.0, grid=grid, inputs=reported, range_times=times,
        range_sensors=sensors, range_values=values, beacons=BEACONS, truth_times=grid,
        truth=truth,
    )  # fmt: skip


@pytest.fixture(scope="module")
def run():
    return simulated_run()


def test_the_likelihood_prefers_the_true_values_to_wrong_ones(run):
    right = UnicycleRanges(BEACONS, TRUE_SCALE)
    best = learning.log_likelihood(run, right, TRUE_NOISE)
    wrong_scale = learning.log_likelihood(run, UnicycleRanges(BEACONS, 1.0), TRUE_NOISE)
    noisier = plaza.Noise(
        3 * TRUE_NOISE.range_std, TRUE_NOISE.speed_density, TRUE_NOISE.turn_density
    )
    quieter = plaza.Noise(
        TRUE_NOISE.range_std / 3, TRUE_NOISE.speed_density, TRUE_NOISE.turn_density
    )
    assert best > wrong_scale
    assert best > learning.log_likelihood(run, right, noisier)
    assert best > learning.log_likelihood(run, right, quieter)


def test_the_fit_finds_the_scale_and_the_range_noise(run):
    found = learning.fit(run, "scale", turn_calibration="none")
    # 75 ranges: the scale to about 0.005, the range noise to about 10 %.
    assert found.range_scale == pytest.approx(TRUE_SCALE, abs=0.015)
    assert found.noise.range_std == pytest.approx(TRUE_NOISE.range_std, rel=0.3)
    assert found.log_likelihood >= learning.log_likelihood(
        run, UnicycleRanges(BEACONS, TRUE_SCALE), TRUE_NOISE
    )
    assert found.parameters == 4 and found.aic == pytest.approx(8 - 2 * found.log_likelihood)
    assert found.system(BEACONS).range_scale == found.range_scale
    # A model that nests it, started where it ended, ends no lower.
    larger = learning.fit(run, "scale and bias", turn_calibration="none", start=found,
                          max_iterations=3)  # fmt: skip
    assert larger.log_likelihood >= found.log_likelihood and larger.parameters == 5


def test_the_likelihood_ratio_test():
    noise = plaza.Noise(1.0, 1.0, 1.0)
    small = learning.Fit("r", "scale", "none", noise, 1.0, log_likelihood=-100.0, parameters=4)
    large = learning.Fit(
        "r", "scale and bias", "none", noise, 1.0, log_likelihood=-98.0, parameters=5
    )
    statistic, dof, p = learning.likelihood_ratio_test(small, large)
    assert (statistic, dof) == (4.0, 1)
    assert p == pytest.approx(0.0455, abs=1e-4)  # chi-square(1) beyond 4: 4.55 %
    with pytest.raises(ValueError, match="more parameters"):
        learning.likelihood_ratio_test(large, small)
    with pytest.raises(ValueError, match="range_model"):
        learning.fit(simulated_run(steps=10), "drift")
