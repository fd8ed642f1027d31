"""The figures' geometry and labels (not their looks)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from agv import plotting
from agv.params import VehicleParams


def test_vehicle_outline_has_the_vehicles_dimensions_at_any_pose():
    p = VehicleParams()
    state = np.array([1.0, -2.0, 0.7, 0.3, 0.0, 0.0])
    parts = plotting.vehicle_outline(p, state)
    chassis = parts["chassis"]
    sides = np.linalg.norm(np.diff(np.vstack([chassis, chassis[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(sorted(sides), sorted([p.Lv, 2 * p.d, p.Lv, 2 * p.d]))
    # The rear wheel's hub is a wheelbase behind the front axle midpoint, along the heading.
    hub = parts["rear_wheel"].mean(axis=0)
    np.testing.assert_allclose(hub, state[:2] - p.L * np.array([np.cos(0.7), np.sin(0.7)]))
    # The rear wheel is long along theta + psi: its long side points that way.
    long_side = parts["rear_wheel"][0] - parts["rear_wheel"][1]
    assert np.linalg.norm(long_side) == pytest.approx(2 * p.rp)
    np.testing.assert_allclose(long_side / np.linalg.norm(long_side), [np.cos(1.0), np.sin(1.0)])
    np.testing.assert_allclose(parts["front_axle"].mean(axis=0), state[:2])


def test_plot_states_labels_every_axis_with_its_unit():
    fig, axes = plotting.new_figure(3, 2, sharex=True)
    t = np.linspace(0, 1, 5)
    plotting.plot_states(axes, t, np.zeros((5, 6)), label="truth")
    labels = [ax.get_ylabel() for ax in axes.ravel()]
    assert labels == list(plotting.STATE_LABELS)
    assert all("[" in label and "]" in label for label in labels)
    assert [ax.get_xlabel() for ax in axes[-1]] == ["time [s]", "time [s]"]
    plt.close(fig)


def test_plot_states_needs_six_axes():
    fig, axes = plotting.new_figure(1, 2)
    with pytest.raises(ValueError, match="axes"):
        plotting.plot_states(axes, [0.0], np.zeros((1, 6)))
    plt.close(fig)


def test_plot_path_needs_params_to_draw_poses():
    fig, axes = plotting.new_figure()
    with pytest.raises(ValueError, match="params"):
        plotting.plot_path(axes[0, 0], np.zeros((3, 6)), poses=[0])
    plt.close(fig)


def test_figure_png_is_a_small_palette_image_at_the_books_resolution():
    from io import BytesIO

    from PIL import Image

    fig, axes = plotting.new_figure(1, 1, height=3.0)
    axes[0, 0].plot(np.linspace(0, 1, 50), np.sin(np.linspace(0, 6, 50)), label="a line")
    axes[0, 0].legend()
    data = plotting.figure_png(fig)
    full = BytesIO()
    fig.savefig(full, format="png", dpi=plotting.style.DPI, bbox_inches="tight")
    plt.close(fig)
    with Image.open(BytesIO(data)) as image:
        assert image.format == "PNG" and image.mode == "P"
        # Cropped to the content: a little under the book's width at the book's resolution.
        assert 0.8 * plotting.BOOK_WIDTH * plotting.style.DPI < image.width
        assert image.width <= plotting.BOOK_WIDTH * plotting.style.DPI
        with Image.open(full) as reference:
            assert image.size == reference.size
    assert len(data) < 0.6 * len(full.getvalue())


def test_the_figure_modules_export_distinct_names():
    """agv.plotting re-exports every module's names: none may hide another's."""
    import importlib
    import itertools
    import pkgutil

    names = [info.name for info in pkgutil.iter_modules(plotting.__path__)]
    modules = [importlib.import_module(f"agv.plotting.{name}") for name in names]
    assert {
        "bound",
        "comparison",
        "consistency",
        "estimation",
        "filtering",
        "robustness",
        "style",
        "vehicle",
    } <= set(names)
    for first, second in itertools.combinations(modules, 2):
        assert not set(first.__all__) & set(second.__all__), (first, second)
    # Every module's names are reachable from the package.
    assert set(plotting.__all__) == {name for module in modules for name in module.__all__}
