"""The book's figures, in one style, every axis labelled with its unit.

Call :func:`use_book_style` once at the top of a chapter; then build figures with
:func:`new_figure` and the drawing functions, which take an axes and return it, so that a
chapter can combine them freely. The functions live in one module per part of the book
(:mod:`agv.plotting.vehicle` for the model chapters, :mod:`agv.plotting.kalman` for the
Gaussian conditioning behind every Kalman filter, :mod:`agv.plotting.estimation`
for the estimators' errors and paths, :mod:`agv.plotting.filtering` for how the filters
work: their timelines, innovations and settings, :mod:`agv.plotting.comparison` for the
unscented transform and the comparison of the estimators, :mod:`agv.plotting.consistency`
for the Monte Carlo evaluation of their consistency, :mod:`agv.plotting.bound` for the
Van Trees bound and observability, :mod:`agv.plotting.robustness` for the
filters on bad data) and are all reachable from here.
"""

from agv.plotting.bound import *  # noqa: F403
from agv.plotting.bound import __all__ as _bound_names
from agv.plotting.comparison import *  # noqa: F403
from agv.plotting.comparison import __all__ as _comparison_names
from agv.plotting.consistency import *  # noqa: F403
from agv.plotting.consistency import __all__ as _consistency_names
from agv.plotting.estimation import *  # noqa: F403
from agv.plotting.estimation import __all__ as _estimation_names
from agv.plotting.filtering import *  # noqa: F403
from agv.plotting.filtering import __all__ as _filtering_names
from agv.plotting.kalman import *  # noqa: F403
from agv.plotting.kalman import __all__ as _kalman_names
from agv.plotting.real_vehicle import *  # noqa: F403
from agv.plotting.real_vehicle import __all__ as _real_vehicle_names
from agv.plotting.robustness import *  # noqa: F403
from agv.plotting.robustness import __all__ as _robustness_names
from agv.plotting.style import *  # noqa: F403
from agv.plotting.style import __all__ as _style_names
from agv.plotting.vehicle import *  # noqa: F403
from agv.plotting.vehicle import __all__ as _vehicle_names

__all__ = [
    *_style_names,
    *_vehicle_names,
    *_kalman_names,
    *_estimation_names,
    *_filtering_names,
    *_comparison_names,
    *_consistency_names,
    *_robustness_names,
    *_bound_names,
    *_real_vehicle_names,
]
