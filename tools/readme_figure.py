"""Draw the README's figure: the case study's true path and the report's end point.

Run from the repository root after ``make venv``::

    .venv/bin/python tools/readme_figure.py            # writes docs/figures/trajectory.png
    .venv/bin/python tools/readme_figure.py --out x.png

The path is the case study (``agv.case_study()``, seed 0) simulated with the derived
equations of motion, with the vehicle drawn at a few instants; the report's printed
equations are drawn dashed, and the end point the report gives is marked.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import agv
from agv import motion, plotting

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "docs" / "figures" / "trajectory.png"
#: The end point of the case study as the report states it, m.
REPORT_END = (6.75, 4.81)
#: Instants at which the vehicle is drawn, s (the first reversal, labelled below the path,
#: is added).
POSE_TIMES = (0.0, 15.0, 22.5, 30.0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=OUTPUT, help="PNG file to write")
    args = parser.parse_args(argv)

    plotting.use_book_style()
    scenario = agv.case_study()
    derived = agv.simulate(scenario, seed=0)
    printed = agv.simulate(scenario, seed=0, variant="report")
    times = sorted({*POSE_TIMES, motion.first_reversal(derived)})
    poses = [int(np.argmin(np.abs(derived.t - time))) for time in times]

    figure, axes = plotting.new_figure(height=5.2)
    ax = axes[0, 0]
    plotting.plot_path(
        ax,
        derived.x,
        params=scenario.params,
        poses=poses,
        label="true path (derived equations)",
        color=plotting.COLORS["derived"],
    )
    plotting.plot_path(
        ax,
        printed.x,
        label="with the report's printed equations",
        color=plotting.COLORS["report"],
        linestyle="--",
    )
    for index in poses[1:]:  # the start is marked on its own
        ax.annotate(
            f"{derived.t[index]:.1f} s",
            tuple(derived.x[index, :2]),
            xytext=(10, -14) if index == poses[1] else (8, 6),
            textcoords="offset points",
            fontsize=8,
            color=plotting.COLORS["derived"],
        )
    ax.plot(*REPORT_END, "o", color=plotting.COLORS["target"], label="end point the report gives")
    ax.plot(0.0, 0.0, "s", color=plotting.COLORS["truth"], label="start")
    ax.set_title("The report's case study, 30 s: where the forklift goes")
    ax.legend(loc="lower right")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
