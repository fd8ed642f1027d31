"""The bad-data chapter's figures: the filters on spoiled data, against the clean runs.

* :func:`spoiled_samples_figure`: one run's samples of some sensors, with the spoiled ones
  marked (moved, or missing);
* :func:`rmse_ratio_figure`: the RMSE over runs on spoiled data over that on clean data,
  against time, per state, with a target ratio (from the RMSE curves, computed or stored);
* :func:`gate_lockout_figure`: one run's errors with their bands and the samples the gate
  rejected, for a few filters side by side;
* :func:`outage_figure`: RMSE and standard deviation of two states around a sensor
  outage, with and without it;
* :func:`recovery_figure`: the fraction of the runs whose error of one state is within a
  tolerance, against time, after a wrong start.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from agv.faults import changed
from agv.measurements import Measurements
from agv.plotting.style import COLORS, SENSOR_LABELS, STATE_LABELS, legend_above, new_figure

__all__ = [
    "gate_lockout_figure",
    "outage_figure",
    "recovery_figure",
    "rmse_ratio_figure",
    "spoiled_samples_figure",
]

#: Short names of the states, for titles and legends.
_STATE_SYMBOLS = (r"$x$", r"$y$", r"$\theta$", r"$\psi$", r"$\dot\psi$", r"$\dot\varphi$")


def _unit(state: int) -> str:
    """The unit of a state's label, with its brackets: ``"[m]"``."""
    return "[" + STATE_LABELS[state].split("[")[1]


def spoiled_samples_figure(
    before: Measurements,
    after: Measurements,
    *,
    sensors: Sequence[str] = ("x", "d_a"),
    height: float = 3.0,
) -> Figure:
    """One run's samples of some sensors after a fault, the spoiled ones marked.

    Parameters
    ----------
    before, after : Measurements
        A single run's samples, clean and spoiled (same records).
    sensors : sequence of str
        One panel per sensor.
    height : float
        Figure height, inches.

    Returns
    -------
    Figure
        Per sensor: the samples the fault left alone (dots), those it moved (crosses, at
        their new values) and those it made missing (ticks along the time axis).
    """
    if before.runs is not None:
        raise ValueError("before must be the measurements of a single run")
    moved = changed(before, after)
    figure, axes = new_figure(1, len(sensors), height=height, sharex=True)
    for ax, sensor in zip(axes[0], sensors, strict=True):
        column = after.sensors == sensor
        t, value, hit = after.times[column], after.values[column], moved[column]
        missing = hit & np.isnan(value)
        ax.plot(t[~hit], value[~hit], ".", ms=2, color=COLORS["measurement"], label="samples")
        ax.plot(
            t[hit & ~missing], value[hit & ~missing], "x", ms=4, color=COLORS["report"],
            label=f"moved: {int(np.sum(hit & ~missing))}",
        )  # fmt: skip
        ax.plot(
            t[missing], np.zeros(int(missing.sum())), "|", ms=8, color="0.3",
            transform=ax.get_xaxis_transform(), label=f"missing: {int(missing.sum())}",
        )  # fmt: skip
        ax.set_ylabel(SENSOR_LABELS[sensor])
        ax.set_xlabel("time [s]")
        ax.legend(loc="best", fontsize=7)
    return figure


def rmse_ratio_figure(
    t: ArrayLike,
    pairs: Mapping[str, tuple[ArrayLike, ArrayLike]],
    *,
    states: Sequence[int] = (0, 1, 2),
    target: float | None = None,
    height: float = 3.0,
) -> Figure:
    """The RMSE over runs on spoiled data divided by the RMSE on clean data, per state.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    pairs : mapping of label to (spoiled, clean)
        For each estimator (or setting), its RMSE over the runs against time, shape
        (K, len(states)), on the spoiled data and on the clean data of the same runs.
    states : sequence of int
        The states of the columns, one panel each.
    target : float, optional
        A ratio to mark with a dotted line.
    height : float
        Figure height, inches.

    Returns
    -------
    Figure
        One axes per state, logarithmic ratio, a dashed line at 1.
    """
    t = np.asarray(t, dtype=float)
    figure, axes = new_figure(1, len(states), height=height, sharey=True)
    for number, (label, (spoiled, clean)) in enumerate(pairs.items()):
        shape = (t.size, len(states))
        ratio = _curves(spoiled, f"pairs[{label!r}] spoiled", shape) / _curves(
            clean, f"pairs[{label!r}] clean", shape
        )
        for column, ax in enumerate(axes[0]):
            ax.plot(t, ratio[:, column], color=f"C{number}", lw=1.1, label=label)
    for ax, state in zip(axes[0], states, strict=True):
        ax.axhline(1.0, color="0.4", lw=0.8, ls="--")
        if target is not None:
            ax.axhline(target, color="0.2", lw=0.9, ls=":", label=f"ratio {target:g}")
        ax.set_yscale("log")
        ax.set_title(_STATE_SYMBOLS[state])
        ax.set_xlabel("time [s]")
    axes[0, 0].set_ylabel("RMSE spoiled / RMSE clean [-]")
    legend_above(figure, axes[0])
    return figure


def gate_lockout_figure(
    t: ArrayLike,
    estimates: Mapping[str, tuple[ArrayLike, ArrayLike, ArrayLike]],
    *,
    states: Sequence[int] = (1, 2),
    height: float = 5.4,
) -> Figure:
    """One run's errors with their +/- 3 sigma bands, and the samples a gate rejected.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    estimates : mapping of label to (error, cov, rejected_times)
        For each filter: its errors (K, 6), covariances (K, 6, 6) and the times of the
        samples its gate rejected (any length). One column per filter.
    states : sequence of int
        The states whose errors are drawn, one row each; a last row counts the rejected
        samples against time.
    height : float
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    columns = len(estimates)
    figure, axes = new_figure(len(states) + 1, columns, height=height, sharex=True)
    for column, (label, (error, cov, rejected)) in enumerate(estimates.items()):
        color = COLORS.get(label.lower(), f"C{column}")
        error = np.asarray(error, dtype=float)
        sigma = np.sqrt(np.diagonal(np.asarray(cov, dtype=float), axis1=-2, axis2=-1))
        for row, state in enumerate(states):
            ax = axes[row, column]
            ax.fill_between(
                t, -3 * sigma[:, state], 3 * sigma[:, state], color=color, alpha=0.2, lw=0,
                label=r"$\pm 3\sigma$",
            )  # fmt: skip
            ax.plot(t, error[:, state], color=color, lw=1.0, label="error")
            ax.set_ylabel(f"error of {STATE_LABELS[state]}")
        times = np.sort(np.asarray(rejected, dtype=float))
        counter = axes[-1, column]
        counter.step(
            np.r_[t[0], times, t[-1]], np.r_[0, np.arange(1, times.size + 1), times.size],
            where="post", color=color,
        )  # fmt: skip
        counter.set_ylabel("samples rejected")
        counter.set_xlabel("time [s]")
        axes[0, column].set_title(f"{label}: {times.size} rejected")
        axes[0, column].legend(loc="upper right", fontsize=7)
    return figure


def outage_figure(
    t: ArrayLike,
    cases: Mapping[str, tuple[ArrayLike, ArrayLike]],
    *,
    window: tuple[float, float],
    shown: tuple[float, float] | None = None,
    states: Sequence[int] = (0, 1),
    height: float = 3.2,
) -> Figure:
    """RMSE over runs (solid) and the filters' own standard deviation (dashed), around an
    outage, per state.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    cases : mapping of label to (rmse, sigma)
        The RMSE over the runs and the standard deviation (the root of the variance
        averaged over the runs), shape (K, len(states)) each.
    window : (float, float)
        The outage, s, shaded.
    shown : (float, float), optional
        The time range shown, s (the whole run by default).
    states : sequence of int
        The states of the columns, one panel each.
    height : float
        Figure height, inches.
    """
    t = np.asarray(t, dtype=float)
    shape = (t.size, len(states))
    figure, axes = new_figure(1, len(states), height=height, sharex=True)
    for column, (ax, state) in enumerate(zip(axes[0], states, strict=True)):
        ax.axvspan(*window, color="0.85", lw=0, label="outage")
        for number, (label, (rms, spread)) in enumerate(cases.items()):
            color = f"C{number}"
            rms = _curves(rms, f"cases[{label!r}] rmse", shape)
            spread = _curves(spread, f"cases[{label!r}] sigma", shape)
            ax.plot(t, rms[:, column], color=color, lw=1.2, label=f"{label}: RMSE")
            ax.plot(t, spread[:, column], color=color, lw=1.0, ls="--", label=rf"{label}: $\sigma$")
        ax.set_yscale("log")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{_STATE_SYMBOLS[state]} {_unit(state)}")
        if shown is not None:
            ax.set_xlim(*shown)
    legend_above(figure, axes[0])
    return figure


def recovery_figure(
    t: ArrayLike,
    within: Mapping[str, ArrayLike],
    *,
    tolerance: float,
    state: int = 2,
    height: float = 3.2,
) -> Figure:
    """After a wrong start: the fraction of the runs whose error of one state is within a
    tolerance, against time.

    Parameters
    ----------
    t : array_like, shape (K,)
        Time, s.
    within : mapping of label to array_like, shape (K,)
        Each estimator's fraction of runs within the tolerance, in [0, 1].
    tolerance : float
        Positive, in the state's unit (named in the axis label).
    state : int
        The state (the heading by default).
    height : float
        Figure height, inches.
    """
    if not tolerance > 0:
        raise ValueError(f"tolerance must be positive, got {tolerance}")
    t = np.asarray(t, dtype=float)
    figure, axes = new_figure(1, 1, height=height)
    ax = axes[0, 0]
    for number, (label, fraction) in enumerate(within.items()):
        fraction = _curves(fraction, f"within[{label!r}]", t.shape)
        if np.any((fraction < 0) | (fraction > 1)):
            raise ValueError(f"within[{label!r}] must be fractions in [0, 1]")
        ax.plot(t, fraction, color=f"C{number}", lw=1.1, label=label)
    within_label = f"|error of {_STATE_SYMBOLS[state]}| ≤ {tolerance:.3g} {_unit(state)[1:-1]}"
    ax.set_ylabel(f"fraction of runs with {within_label} [-]")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("time [s]")
    legend_above(figure, [ax])
    return figure


def _curves(value: ArrayLike, name: str, shape: tuple[int, ...]) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    return array
