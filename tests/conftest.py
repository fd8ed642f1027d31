"""Fixtures that several test modules share: runs of the report's scenarios, made once.

A run is immutable (its arrays are read-only), so one simulation can serve every test
that reads it; each test process (each pytest-xdist worker) makes a run at most once.
"""

from __future__ import annotations

import pytest

import agv
from agv.simulation import Run


class Simulated:
    """``agv.simulate`` of the report's scenarios, each (scenario, seed, variant) made once."""

    def __init__(self) -> None:
        self._runs: dict[tuple[str, int, int, str], Run] = {}

    def _get(self, key: tuple[str, int, int, str], scenario: agv.Scenario) -> Run:
        if key not in self._runs:
            _, _, seed, variant = key
            self._runs[key] = agv.simulate(scenario, seed, variant=variant)
        return self._runs[key]

    def case_study(self, seed: int, variant: str = "derived") -> Run:
        """The case study (``agv.case_study()``) simulated with ``seed``."""
        return self._get(("case study", 0, seed, variant), agv.case_study())

    def validation(self, case: int, seed: int, variant: str = "derived") -> Run:
        """Validation case ``case`` (0, 1, 2 of ``agv.validation_cases()``) with ``seed``."""
        return self._get(("validation", case, seed, variant), agv.validation_cases()[case])


@pytest.fixture(scope="session")
def simulated() -> Simulated:
    return Simulated()
