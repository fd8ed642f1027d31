"""The Monte Carlo chapter's figures and tables: errors and their consistency over many runs.

What to draw is given as a mapping of labels to *entries*, ``(result, name)``: an
:class:`agv.montecarlo.MonteCarlo` result and the name of one of its configurations, so
that one figure can set configurations of several results side by side. In the order given:

* :func:`monte_carlo_rmse_figure`: the RMSE over the runs against time, per state, with
  its 95 % confidence band;
* :func:`consistency_figure` (and :func:`plot_average_nees`, :func:`plot_average_nis`):
  the averaged NEES and NIS against time, with the bands a consistent filter stays in;
* :func:`normalised_errors_figure`: each state's mean ``e_i^2 / P_ii``, one panel per
  entry, which shows which states a filter is over-confident about, and when;
* :func:`components_figure`: measures of a Gaussian-sum filter against its number of
  components, and :func:`mixture_weights_figure`: how many of them count, against time;
* :func:`window_consistency_figure`: the same state by state over windows of time, each
  mean with its confidence interval over the runs;
* :func:`criteria_table`: criteria of consistency measured with those intervals, met or
  missed;
* :func:`late_rmse_table`, :func:`consistency_table`, :func:`normalised_errors_table`:
  one row of numbers per entry, as Markdown (the errors after the transient; the NEES per
  degree of freedom, the NIS per sample and the cost; each state's normalised error), the
  consistency with confidence intervals over the runs.

An entry's colour is ``COLORS[name]`` if the book has one for its name (``ekf``, ``ukf``,
...), else the next colour of matplotlib's cycle that no other entry of the figure has.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from agv.filters.mixture import effective_size
from agv.metrics import chi2_band, rmse
from agv.montecarlo import MonteCarlo
from agv.plotting.comparison import label_rmse_panels, markdown_table
from agv.plotting.style import COLORS, STATE_LABELS, legend_above, new_figure
from agv.statistics import Interval, bootstrap_mean, window_means

__all__ = [
    "components_figure",
    "consistency_figure",
    "consistency_table",
    "criteria_table",
    "farthest",
    "interval_text",
    "late_rmse_table",
    "mixture_weights_figure",
    "monte_carlo_rmse_figure",
    "normalised_errors_figure",
    "normalised_errors_table",
    "plot_average_nees",
    "plot_average_nis",
    "state_windows",
    "window_consistency_figure",
]

#: What to draw: label -> (a Monte Carlo result, the name of one of its configurations).
Entries = Mapping[str, tuple[MonteCarlo, str]]
#: Colour of a band a consistent estimator stays in.
_BAND = "0.55"


def _check(entries: Entries, *, same_runs: bool = False) -> int:
    """Check the entries; return their number of runs (that of the first)."""
    if not entries:
        raise ValueError("entries must hold at least one (result, name)")
    for label, (result, name) in entries.items():
        if name not in result.names:
            raise ValueError(f"{label!r}: {name!r} is not in the result {list(result.names)}")
    runs = {result.runs for result, _ in entries.values()}
    if same_runs and len(runs) > 1:
        raise ValueError(f"the entries must share one number of runs for one band, got {runs}")
    return next(iter(entries.values()))[0].runs


def _colors(entries: Entries) -> dict[str, str]:
    """The book's colour of each entry whose name has one; unused cycle colours for the rest."""
    names = {label: name for label, (_, name) in entries.items()}
    taken = {COLORS[name] for name in names.values() if name in COLORS}
    free = iter([f"C{i}" for i in range(10) if f"C{i}" not in taken] * 2)
    return {label: COLORS[name] if name in COLORS else next(free) for label, name in names.items()}


def monte_carlo_rmse_figure(
    entries: Entries,
    *,
    until: float | None = None,
    log: bool = True,
    height: float = 6.4,
) -> Figure:
    """The RMSE over the runs at each time, per state, with its 95 % confidence band.

    The band is :meth:`~agv.montecarlo.MonteCarlo.rmse_band`: where the true RMS error
    lies, given the measured one, if the errors are zero-mean Gaussian.

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        The configurations to draw, with their legend labels.
    until : float, optional
        Last time shown, s.
    log : bool
        Logarithmic y axes.
    height : float
        Figure height, inches.
    """
    _check(entries)
    colors = _colors(entries)
    figure, axes = new_figure(3, 2, height=height, sharex=True)
    for label, (result, name) in entries.items():
        rms, band = result.rmse(name), result.rmse_band(name)
        for index, ax in enumerate(axes.ravel()):
            ax.plot(result.t, rms[:, index], color=colors[label], lw=1.0, label=label)
            ax.fill_between(result.t, band[:, index, 0], band[:, index, 1],
                            color=colors[label], alpha=0.25, lw=0)  # fmt: skip
    label_rmse_panels(axes, log=log)
    if until is not None:
        axes[0, 0].set_xlim(0.0, until)
    axes[0, 0].legend(loc="upper right", fontsize=7)
    return figure


def plot_average_nees(ax: Axes, entries: Entries, *, log: bool = True) -> Axes:
    """The NEES averaged over the runs against time, with its two-sided 95 % band.

    Parameters
    ----------
    ax : Axes
    entries : mapping of label to (MonteCarlo, name)
        The configurations to draw, with their legend labels; all of one number of runs.
    log : bool
        A logarithmic y axis (an over-confident filter's NEES is far above the band).
    """
    runs = _check(entries, same_runs=True)
    colors = _colors(entries)
    lower, upper = next(iter(entries.values()))[0].nees_band()
    ax.axhspan(lower, upper, color=_BAND, alpha=0.35, lw=0, label=f"95 % band, {runs} runs")
    for label, (result, name) in entries.items():
        ax.plot(result.t, result.average_nees(name), color=colors[label], lw=1.0, label=label)
    ax.set_ylabel(r"averaged NEES $\bar\varepsilon_x$")
    ax.set_xlabel("time [s]")
    if log:
        ax.set_yscale("log")
    return ax


def plot_average_nis(ax: Axes, entries: Entries) -> Axes:
    """The NIS averaged over the runs at each update, per degree of freedom, with its band.

    An update's degrees of freedom are its samples, so the band of the averaged NIS moves
    with them; divided by the mean number of samples, the averaged NIS is 1 for a
    consistent filter, and its band (that of the first entry) is drawn around 1 as a
    shaded step.

    Parameters
    ----------
    ax : Axes
    entries : mapping of label to (MonteCarlo, name)
        Filters (a smoother has no innovations), with their legend labels; all of one
        number of runs.
    """
    runs = _check(entries, same_runs=True)
    colors = _colors(entries)
    for number, (label, (result, name)) in enumerate(entries.items()):
        time, average, band = result.average_nis(name)
        dof = result.dof[name].sum(axis=0)
        dof = dof[dof > 0] / runs
        if number == 0:
            ax.fill_between(time, band[:, 0] / dof, band[:, 1] / dof, step="mid", color=_BAND,
                            alpha=0.35, lw=0, label=f"95 % band, {runs} runs")  # fmt: skip
        ax.plot(time, average / dof, ".", ms=1.5, color=colors[label], label=label)
    ax.set_ylabel("averaged NIS per sample")
    ax.set_xlabel("time [s]")
    ax.set_yscale("log")
    return ax


def consistency_figure(
    entries: Entries,
    *,
    until: float | None = None,
    nis: bool = True,
    height: float | None = None,
) -> Figure:
    """The averaged NEES (top) and, for filters, the averaged NIS per sample (bottom), each
    with the band of a consistent estimator.

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        The configurations to draw, with their legend labels; all of one number of runs.
    until : float, optional
        Last time shown, s.
    nis : bool
        Draw the NIS panel.
    height : float, optional
        Figure height, inches (3.2 per panel by default).
    """
    rows = 2 if nis else 1
    figure, axes = new_figure(rows, 1, height=3.2 * rows if height is None else height,
                              sharex=True)  # fmt: skip
    plot_average_nees(axes[0, 0], entries)
    if nis:
        plot_average_nis(axes[1, 0], entries)
        axes[0, 0].set_xlabel("")
    legend_above(figure, axes[:, 0], markerscale=6.0)
    if until is not None:
        axes[0, 0].set_xlim(0.0, until)
    return figure


def normalised_errors_figure(
    entries: Entries,
    *,
    until: float | None = None,
    ncols: int | None = None,
    height: float | None = None,
) -> Figure:
    """Each state's normalised error ``e_i^2 / P_ii``, averaged over the runs, against time:
    one panel per entry, one line per state, with the 95 % band of an average of ``N``
    chi-square variables of one degree of freedom.

    Above the band the filter is over-confident about that state (its variance is smaller
    than its squared error's mean); below it, conservative.

    Parameters
    ----------
    entries : mapping of title to (MonteCarlo, name)
        The configurations, one panel each, and the panels' titles.
    until : float, optional
        Last time shown, s.
    ncols : int, optional
        Panels per row (all in one row by default).
    height : float, optional
        Figure height, inches (3.4 per row by default).
    """
    _check(entries)
    ncols = len(entries) if ncols is None else ncols
    nrows = -(-len(entries) // ncols)
    figure, axes = new_figure(nrows, ncols, height=3.4 * nrows if height is None else height,
                              sharex=True, sharey=True)  # fmt: skip
    for ax in axes.ravel()[len(entries) :]:
        ax.set_visible(False)
    for ax, (title, (result, name)) in zip(axes.ravel(), entries.items(), strict=False):
        lower, upper = chi2_band(1, result.runs)
        ax.axhspan(lower, upper, color=_BAND, alpha=0.35, lw=0,
                   label=f"95 % band, {result.runs} runs")  # fmt: skip
        values = result.normalised_errors(name)
        for index, state in enumerate(STATE_LABELS):
            ax.plot(result.t, values[:, index], color=f"C{index}", lw=0.9,
                    label=state.split(" [")[0])  # fmt: skip
        ax.set_title(title)
        ax.set_yscale("log")
        ax.set_xlabel("time [s]")
        if until is not None:
            ax.set_xlim(0.0, until)
    for ax in axes[:, 0]:
        ax.set_ylabel(r"mean of $e_i^2 / P_{ii}$")
    axes.ravel()[len(entries) - 1].legend(loc="lower right", fontsize=7, ncols=2)
    return figure


def components_figure(
    components: Sequence[int],
    fractions: Mapping[str, ArrayLike],
    rmse: Mapping[str, ArrayLike],
    *,
    targets: Mapping[str, float] | None = None,
    rmse_label: str = "RMSE, relative to one component",
    height: float = 3.4,
) -> Figure:
    """Measures of a Gaussian-sum filter against its number of components ``n_c``.

    Left: fractions (of grid steps with the averaged NEES in its band, of updates with the
    NIS in its band, ...), with the targets as dashed lines of the same colour. Right:
    RMSEs.

    Parameters
    ----------
    components : sequence of int
        The values of ``n_c``, in increasing order.
    fractions : mapping of label to array_like of shape (len(components),)
        Fractions in [0, 1].
    rmse : mapping of label to array_like of shape (len(components),)
        RMSEs (for example of each state over a window, divided by the one-component
        filter's, so that states of different units share the axis).
    targets : mapping of label to float, optional
        A target for some of ``fractions``' labels.
    rmse_label : str
        The right axis's label.
    height : float
        Figure height, inches.
    """
    components = np.asarray(components)
    targets = {} if targets is None else dict(targets)
    figure, axes = new_figure(1, 2, height=height, sharex=True)
    left, right = axes[0]
    for ax, series, marker, offset in (
        (left, fractions, "o-", 0),
        (right, rmse, "s-", len(fractions)),
    ):
        for number, (label, values) in enumerate(series.items()):
            values = np.asarray(values, dtype=float)
            if values.shape != components.shape:
                raise ValueError(f"{label!r} must have one value per n_c, got {values.shape}")
            color = f"C{number + offset}"
            ax.plot(components, values, marker, color=color, label=label)
            if ax is left and label in targets:
                ax.axhline(targets[label], color=color, ls="--", lw=0.9)
    left.set_ylabel("fraction inside the 95 % band")
    left.set_ylim(0.0, 1.02)
    right.set_ylabel(rmse_label)
    for ax in axes[0]:
        ax.set_xlabel("components $n_c$")
        ax.set_xticks(components)
        ax.legend(loc="best", fontsize=7)
    return figure


def mixture_weights_figure(
    time: ArrayLike,
    weights: ArrayLike,
    *,
    quantiles: tuple[float, float] = (0.1, 0.9),
    height: float = 3.0,
) -> Figure:
    """How many components of a Gaussian sum count, against time: the effective number
    ``1 / sum_l w_l^2`` over runs, its median and a quantile band.

    Parameters
    ----------
    time : array_like, shape (E,)
        The events' times, s.
    weights : array_like, shape (N, n_c, E)
        The weights of the ``n_c`` components after each event, in each of ``N`` runs (a
        Gaussian-sum filter result's ``weights``).
    quantiles : (float, float)
        The band's quantiles over the runs.
    height : float
        Figure height, inches.
    """
    time = np.asarray(time, dtype=float)
    weights = np.asarray(weights, dtype=float)
    if weights.ndim != 3 or weights.shape[-1] != time.size:
        raise ValueError(f"weights must have shape (N, n_c, {time.size}), got {weights.shape}")
    effective = effective_size(weights)
    low, high = np.quantile(effective, quantiles, axis=0)
    figure, axes = new_figure(1, 1, height=height)
    ax = axes[0, 0]
    band = f"{quantiles[0]:.0%} to {quantiles[1]:.0%} of {weights.shape[0]} runs"
    ax.fill_between(time, low, high, color="C0", alpha=0.25, lw=0, label=band)
    ax.plot(time, np.median(effective, axis=0), color="C0", label="median")
    ax.axhline(weights.shape[1], color="0.5", lw=0.8, ls=":", label=f"$n_c$ = {weights.shape[1]}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"effective components $1/\sum_\ell w_\ell^2$")
    ax.set_ylim(0.0, weights.shape[1] + 0.5)
    ax.legend(loc="upper right", fontsize=8)
    return figure


def late_rmse_table(entries: Entries, *, late: float = 10.0) -> str:
    """One Markdown row per entry: its RMSE after ``late`` per state, pooled over the runs,
    in thousandths of the states' units, each with two significant digits.

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        The configurations, in the table's order, with their labels.
    late : float
        Time, s.
    """
    _check(entries)
    header = ["configuration", *(_milli(label) for label in STATE_LABELS)]
    rows = {
        label: 1e3 * rmse(result.errors[name][:, result.t >= late], axis=(0, 1))
        for label, (result, name) in entries.items()
    }
    return markdown_table(header, rows, fmt=_significant, missing="-")


def consistency_table(
    entries: Entries, *, after: float = 5.0, seed: int | np.random.SeedSequence = 0
) -> str:
    """One Markdown row per entry: its runs, its NEES per degree of freedom and its NIS per
    sample from ``after`` on, each the mean over the runs of one value per run with its
    95 % studentized bootstrap interval over the runs (:func:`agv.statistics.bootstrap_mean`),
    and its CPU time per run.

    A consistent estimator has both near 1. The intervals come from the runs' own spread,
    not from a chi-square distribution, so they hold for errors that are not Gaussian (a
    Gaussian sum's, a filter that loses some runs).

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        The configurations, in the table's order, with their labels.
    after : float
        Time, s.
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap.
    """
    _check(entries)
    header = ["configuration", "runs", f"NEES/$n$ after {after:g} s (95 % interval)"]
    header += [f"NIS per sample after {after:g} s (95 % interval)", "CPU [ms/run]"]
    rows = {}
    for label, (result, name) in entries.items():
        nees = bootstrap_mean(result.run_nees(name, after), seed=seed)
        nis = "-"
        if result.nis[name] is not None:
            nis = interval_text(bootstrap_mean(result.run_nis(name, after), seed=seed))
        cells = (label, f"{result.runs:,d}", interval_text(nees), nis)
        rows[cells] = [1e3 * result.seconds[name]]
    return markdown_table(header, rows, fmt=_significant, missing="-")


def normalised_errors_table(
    entries: Entries, *, after: float = 5.0, seed: int | np.random.SeedSequence = 0
) -> str:
    """One Markdown row per entry: each state's mean ``e_i^2 / P_ii`` from ``after`` on,
    with its 95 % studentized bootstrap interval over the runs (one value per run: its
    average over those times).

    1 for a consistent estimator; above, it is over-confident about the state, below,
    cautious. One NEES can hide a state above 1 behind another below it; this table
    cannot.

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        The configurations, in the table's order, with their labels.
    after : float
        Time, s.
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap.
    """
    _check(entries)
    header = ["configuration", *(label.split(" [")[0] for label in STATE_LABELS)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, (result, name) in entries.items():
        late = result.run_normalised_errors(name)[:, result.times_between(after)]
        ratios = bootstrap_mean(late.mean(axis=1), seed=seed)
        cells = [interval_text(ratios, index) for index in range(len(STATE_LABELS))]
        lines.append("| " + " | ".join([label, *cells]) + " |")
    return "\n".join(lines)


def state_windows(
    result: MonteCarlo,
    name: str,
    *,
    start: float,
    width: float = 1.0,
    stop: float | None = None,
    seed: int | np.random.SeedSequence = 0,
) -> tuple[np.ndarray, Interval]:
    """Each state's mean ``e_i^2 / P_ii`` over windows of time, with its 95 % studentized
    bootstrap interval over the runs (one draw of runs serves every window and state).

    Returns
    -------
    edges : numpy.ndarray, shape (W + 1,)
        The windows' ends, s (:func:`agv.statistics.window_means`).
    ratios : agv.statistics.Interval
        Shape (W, 6).
    """
    edges, means = window_means(
        result.run_normalised_errors(name), result.t, start=start, width=width, stop=stop
    )
    return edges, bootstrap_mean(means, seed=seed)


def farthest(interval: Interval) -> tuple[int, ...]:
    """The index of the mean farthest from 1 as a ratio (``|log value|`` largest)."""
    value = np.asarray(interval.value)
    return tuple(int(i) for i in np.unravel_index(np.argmax(np.abs(np.log(value))), value.shape))


def criteria_table(
    entries: Entries,
    *,
    nees: tuple[float, float],
    states: tuple[float, float],
    nis: tuple[float, float],
    after: float = 5.0,
    windows_from: float = 3.0,
    width: float = 1.0,
    seed: int | np.random.SeedSequence = 0,
) -> str:
    """Three criteria of consistency per entry, measured, as Markdown rows: NEES/n from
    ``after`` on, each state's ``e_i^2 / P_ii`` in every window of ``width`` from
    ``windows_from`` on, and the NIS per sample from ``after`` on, each met if its whole
    95 % interval over the runs lies in the accepted range.

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        Filters (they need innovations), with their labels.
    nees, states, nis : (float, float)
        The accepted ranges.
    after, windows_from, width : float
        Times and the windows' length, s.
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap.
    """
    _check(entries)
    symbols = [label.split(" [")[0] for label in STATE_LABELS]
    lines = ["| filter | criterion | accepted | measured | |", "|---|---|---|---|---|"]
    for label, (result, name) in entries.items():
        nees_n = bootstrap_mean(result.run_nees(name, after), seed=seed)
        nis_n = bootstrap_mean(result.run_nis(name, after), seed=seed)
        edges, ratios = state_windows(result, name, start=windows_from, width=width, seed=seed)
        outside = ~ratios.within(*states)
        window, state = farthest(ratios)
        worst = (f"{outside.sum()} of {outside.size} outside; farthest from 1: "
                 f"{symbols[state]}, {edges[window]:g} to {edges[window + 1]:g} s, "
                 f"{interval_text(ratios, (window, state))}")  # fmt: skip
        rows = (
            (f"NEES/$n$ after {after:g} s", nees, interval_text(nees_n), nees_n.within(*nees)),
            (f"each state's $e^2/P$, every {width:g} s window from {windows_from:g} s on", states,
             worst, not outside.any()),
            (f"NIS per sample after {after:g} s", nis, interval_text(nis_n), nis_n.within(*nis)),
        )  # fmt: skip
        for what, (low, high), measured, met in rows:
            verdict = "met" if bool(met) else "missed"
            lines.append(f"| {label} | {what} | {low:g} to {high:g} | {measured} | {verdict} |")
    return "\n".join(lines)


def interval_text(interval: Interval, index: int | tuple[int, ...] = ()) -> str:
    """A mean with its interval as the tables write it, three significant digits each:
    ``1.04 (0.981–1.10)``.

    Parameters
    ----------
    interval : agv.statistics.Interval
    index : int or tuple of int
        The entry, for an interval of several.
    """
    value, low, high = (float(np.asarray(a)[index]) for a in (interval.value, interval.low,
                                                            interval.high))  # fmt: skip
    return f"{_significant(value, 3)} ({_significant(low, 3)}–{_significant(high, 3)})"


def window_consistency_figure(
    entries: Entries,
    *,
    start: float = 0.0,
    width: float = 1.0,
    stop: float | None = None,
    target: tuple[float, float] | None = None,
    seed: int | np.random.SeedSequence = 0,
    height: float = 7.0,
) -> Figure:
    """Each state's mean ``e_i^2 / P_ii`` over windows of time, with its 95 % interval over
    the runs: one panel per state, one series of points per entry.

    Each run's ratio is averaged over each window (:func:`agv.statistics.window_means`),
    and the mean over the runs is drawn with its studentized bootstrap interval
    (:func:`agv.statistics.bootstrap_mean`, runs resampled whole, so the interval keeps the
    correlation of a run's windows and states). 1 is a consistent estimator; above it the
    estimator is over-confident about that state, below it cautious.

    Parameters
    ----------
    entries : mapping of label to (MonteCarlo, name)
        The configurations to draw, with their legend labels.
    start, width : float
        The first window's start and every window's length, s.
    stop : float, optional
        The last window's end at the latest, s (the last time by default).
    target : (float, float), optional
        A range to shade, the ratios a criterion accepts.
    seed : int or numpy.random.SeedSequence
        Seed of the bootstrap.
    height : float
        Figure height, inches.
    """
    _check(entries)
    colors = _colors(entries)
    figure, axes = new_figure(3, 2, height=height, sharex=True, sharey=True)
    shift = 0.5 * width / (len(entries) + 1)
    for number, (label, (result, name)) in enumerate(entries.items()):
        edges, ratios = state_windows(result, name, start=start, width=width, stop=stop, seed=seed)
        centres = 0.5 * (edges[:-1] + edges[1:]) + shift * (number - (len(entries) - 1) / 2)
        for index, ax in enumerate(axes.ravel()):
            value = ratios.value[:, index]
            spread = [value - ratios.low[:, index], ratios.high[:, index] - value]
            ax.errorbar(centres, value, yerr=spread, fmt="o", ms=2.5, lw=0.9,
                        color=colors[label], label=label)  # fmt: skip
    for index, ax in enumerate(axes.ravel()):
        if target is not None:
            ax.axhspan(*target, color=_BAND, alpha=0.35, lw=0,
                       label=f"accepted, {target[0]:g} to {target[1]:g}")  # fmt: skip
        ax.axhline(1.0, color="0.3", lw=0.8, ls=":", label="consistent: 1")
        ax.set_yscale("log")
        symbol = STATE_LABELS[index].split(" [")[0]
        ax.set_ylabel(f"mean $e^2/P$ of {symbol} [-]")
    for ax in axes[-1]:
        ax.set_xlabel(f"time [s], {width:g} s windows")
    legend_above(figure, axes.ravel())
    return figure


def _significant(value: float, digits: int = 2) -> str:
    """A number with ``digits`` significant digits, never in exponent form, with thousands
    separators from 1,000 on; zero is ``0``."""
    if value == 0:
        return "0"
    text = np.format_float_positional(
        float(value), precision=digits, unique=False, fractional=False, trim="k"
    ).rstrip(".")
    if abs(value) >= 1000:
        return f"{float(text):,.0f}"
    return text


def _milli(label: str) -> str:
    """A state's label with its unit in thousandths: ``[m]`` -> ``[mm]``."""
    symbol, unit = label.split(" [")
    return f"{symbol} [m{unit}"
