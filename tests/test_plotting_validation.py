"""Tests of the 02-validation figures in agv.plotting: instants, travel arrows, the zoom."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import plotting
from agv.params import VehicleParams


def _states(phi_dot, psi):
    """Three states along x, heading +x, with the given spin rate and steering angle."""
    states = np.zeros((3, 6))
    states[:, 0] = [0.0, 5.0, 10.0]
    states[:, 3] = psi
    states[:, 5] = phi_dot
    return states


def _arrows(ax):
    return [child for child in ax.texts if getattr(child, "arrow_patch", None) is not None]


@pytest.mark.parametrize(
    ("phi_dot", "psi", "sign"), [(2.0, 0.0, 1), (2.0, 3.0, -1), (-2.0, 0.0, -1)]
)
def test_travel_arrow_points_along_the_signed_speed(phi_dot, psi, sign):
    fig, ax = plt.subplots()
    states = _states(phi_dot, psi)
    plotting.mark_instants(
        ax, [0.0, 1.0, 2.0], states, [1.0], params=VehicleParams(), travel_color="C0",
        heading_length=2.0,
    )  # fmt: skip
    heading, travel = _arrows(ax)[:2]
    assert heading.xy == pytest.approx((7.0, 0.0))
    assert travel.xy == pytest.approx((5.0 + sign * 2.0, 0.0))
    assert [text.get_text() for text in ax.texts if text.get_text()] == ["1 s"]
    plt.close(fig)


def test_validation_path_with_zoom():
    fig, axes = plotting.new_figure(1, 2)
    paths = {"derived": _states(1.0, 0.0), "report": _states(1.0, 0.0) + 0.1}
    plotting.plot_validation_path(
        axes[0, 0], [0.0, 1.0, 2.0], paths, params=VehicleParams(), instants=(0.0, 2.0),
        heading_length=1.0, zoom_ax=axes[0, 1], zoom_limits=((-3.0, 3.0), (-1.0, 1.0)),
        zoom_instants=(0.0,),
    )  # fmt: skip
    # two paths on each axes, plus the front axle of each vehicle drawn
    assert len(axes[0, 0].get_lines()) == 2 + 2 and len(axes[0, 1].get_lines()) == 2 + 1
    assert axes[0, 1].get_xlim() == (-3.0, 3.0)
    labels = [text.get_text() for text in axes[0, 0].get_legend().get_texts()]
    assert labels == ["derived equations", "report's printed equations"]
    with pytest.raises(ValueError, match="zoom_limits"):
        plotting.plot_validation_path(
            axes[0, 0], [0.0, 1.0, 2.0], paths, params=VehicleParams(), instants=(),
            heading_length=1.0, zoom_ax=axes[0, 1],
        )  # fmt: skip
    plt.close(fig)
