"""How a pytest session of this repository shares the cores (pytest-xdist).

``make test`` runs the unit tests and the notebooks (nbval) in one session with
``-n <cores> --dist loadfile --no-loadscope-reorder``: pytest-xdist hands each worker one
file at a time, in the order of the collection, so that

* a notebook's cells, which share one kernel and run in order, stay on one worker;
* a test module's module-scoped fixtures (a batch of runs, a derivation) are made once,
  not once on each worker.

This hook orders the files longest first, by their ``test`` budget in
``tools/page_budget.json`` (CPU seconds; a file without one counts as one second), so that
the last files to start are short and neither worker waits long for the other at the end.
The sort is stable: the cells of a notebook and the tests of a module keep their order.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent
BUDGET = json.loads((ROOT / "tools" / "page_budget.json").read_text(encoding="utf-8"))["test"]


def file_of(item: pytest.Item) -> str:
    """The notebook or test module of ``item``, as a path from the repository's root."""
    path = Path(str(item.path)).resolve()
    try:
        return path.relative_to(ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    items.sort(key=lambda item: -BUDGET.get(file_of(item), 1.0))
