"""Execute the book's pages in a pool of processes, longest first, and time each one.

The book's notebooks are independent of one another: each runs in a fresh kernel with
its own folder as working directory, and nothing one writes is read by another
(cross-page glue is resolved by Sphinx after every page is read). So they can run side
by side, as many at a time as the machine has cores. Sphinx's own parallel read hands
each process a fixed chunk of pages in name order, which leaves one core idle while the
other works through the longest chapters; here a pool takes the pages longest first
(by their budget in ``tools/page_budget.json``), which keeps both busy to the end.

Each page is executed exactly as myst-nb executes it in a build (the same reader, the
same ``jupyter_cache`` execution call, the same timeout, errors not allowed). With
``--cache DIR`` the executed notebooks are stored in a jupyter-cache there, which is
what ``tools/build_book.py`` does before Sphinx reads the pages in myst-nb's cache mode:
Sphinx then renders these outputs instead of executing the pages a second time.

For each page the script prints the wall-clock time and the CPU time of its kernel and
of every process the kernel started (a chapter's Monte Carlo workers included), and the
budget it is given; ``--cells N`` also prints each page's N slowest cells.

Usage, from the repository root::

    .venv/bin/python tools/execute_pages.py                    # every page, two at a time
    .venv/bin/python tools/execute_pages.py --jobs 1 --cells 5 notebooks/03-case-study.ipynb
    AGV_QUICK=1 .venv/bin/python tools/execute_pages.py        # as make test runs them
    .venv/bin/python tools/execute_pages.py --json times.json  # the timings as JSON
    .venv/bin/python tools/execute_pages.py --save /tmp/executed  # keep the executed pages
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path

import nbformat
import yaml

ROOT = Path(__file__).resolve().parent.parent
BUDGET_FILE = ROOT / "tools" / "page_budget.json"
#: Seconds a cell may run, as in ``_config.yml`` (``execute: timeout``).
TIMEOUT = 600


@dataclass
class Timing:
    """How long one page took: wall clock, CPU of its kernel and the kernel's children."""

    page: str
    wall: float
    cpu: float
    cells: list[tuple[int, float]] = field(default_factory=list)
    error: str | None = None


def toc_files(toc: Path = ROOT / "_toc.yml") -> list[str]:
    """Every ``file`` entry of a jb-book table of contents, root first, in order."""
    data = yaml.safe_load(toc.read_text(encoding="utf-8"))
    found = [data["root"]]

    def walk(node: object) -> None:
        if isinstance(node, dict):
            if "file" in node:
                found.append(node["file"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk({key: value for key, value in data.items() if key != "root"})
    return found


def _reader(path: Path):
    """myst-nb's reader for ``path`` (the one a build uses), or None for a plain page."""
    from myst_nb.core.config import NbParserConfig
    from myst_nb.core.read import create_nb_reader
    from myst_parser.config.main import MdParserConfig

    text = path.read_text(encoding="utf-8")
    reader = create_nb_reader(str(path), MdParserConfig(), NbParserConfig(), text)
    return None if reader is None else (reader, text)


def read_page(path: Path) -> nbformat.NotebookNode:
    """The notebook a build executes for ``path`` (an ``.ipynb`` or a MyST notebook)."""
    found = _reader(path)
    if found is None:
        raise ValueError(f"{path} is not a notebook (no myst-nb reader takes it)")
    reader, text = found
    return reader.read(text)


def book_pages(root: Path = ROOT) -> list[Path]:
    """The pages of the book that execute code, in table-of-contents order."""
    pages = []
    for entry in toc_files(root / "_toc.yml"):
        for suffix in (".ipynb", ".md"):
            path = root / f"{entry}{suffix}"
            if path.exists():
                if _reader(path) is not None:
                    pages.append(path)
                break
    return pages


def budgets(kind: str = "book") -> dict[str, float]:
    """Each page's execution budget in CPU seconds, by its path from the root: in a book
    build (``kind="book"``) or under nbval with ``AGV_QUICK=1`` (``"test"``)."""
    data = json.loads(BUDGET_FILE.read_text(encoding="utf-8"))
    return {page: float(seconds) for page, seconds in data[kind].items()}


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def execute_page(path: Path, cells: bool = False) -> tuple[nbformat.NotebookNode, Timing]:
    """Execute one page in a fresh kernel as myst-nb does; return it with its timing.

    The CPU time is that of the processes this one waited for during the execution: the
    kernel, and through it every process the kernel waited for.
    """
    from jupyter_cache.executors.utils import single_nb_execution

    nb = read_page(path)
    started: dict[int, float] = {}
    cell_times: list[tuple[int, float]] = []
    hooks = {}
    if cells:
        hooks = {
            "on_cell_start": lambda cell, cell_index: started.__setitem__(
                cell_index, time.perf_counter()
            ),
            "on_cell_executed": lambda cell, cell_index, execute_reply: cell_times.append(
                (cell_index, time.perf_counter() - started[cell_index])
            ),
        }
    cpu_before = _children_cpu()
    wall_before = time.perf_counter()
    result = single_nb_execution(
        nb,
        cwd=str(path.parent.resolve()),
        timeout=TIMEOUT,
        allow_errors=False,
        meta_override=True,
        **hooks,
    )
    timing = Timing(
        page=page_name(path),
        wall=time.perf_counter() - wall_before,
        cpu=_children_cpu() - cpu_before,
        cells=sorted(cell_times, key=lambda item: -item[1]),
        error=result.exc_string,
    )
    return result.nb, timing


def budget_kind() -> str:
    """``"test"`` under ``AGV_QUICK=1`` (the pages as ``make test`` runs them), else ``"book"``."""
    return "test" if os.environ.get("AGV_QUICK") == "1" else "book"


def page_name(path: Path) -> str:
    """A page's name in the budget: its path from the repository's root."""
    try:
        return path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def longest_first(pages: list[Path]) -> list[Path]:
    """The pages ordered by budget, largest first (pages without one go last)."""
    budget = budgets(budget_kind())
    return sorted(pages, key=lambda path: -budget.get(page_name(path), 0.0))


def execute_pages(
    pages: list[Path], jobs: int, cells: bool = False, report=print
) -> list[tuple[Path, nbformat.NotebookNode, Timing]]:
    """Execute ``pages`` with ``jobs`` at a time, longest first; return them as they end."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    done = []
    budget = budgets(budget_kind())
    with ProcessPoolExecutor(jobs) as pool:
        futures = {pool.submit(execute_page, path, cells): path for path in longest_first(pages)}
        for future in as_completed(futures):
            path = futures[future]
            nb, timing = future.result()
            allowed = budget.get(timing.page)
            over = "" if allowed is None or timing.cpu <= allowed else "  OVER BUDGET"
            report(
                f"{timing.page}: {timing.wall:.1f} s wall, {timing.cpu:.1f} s CPU"
                f" (budget {allowed if allowed is not None else '-'} s){over}"
                + ("  FAILED" if timing.error else "")
            )
            for index, seconds in timing.cells[:cells] if cells else ():
                report(f"    cell {index}: {seconds:.1f} s")
            done.append((path, nb, timing))
    return done


def store_in_cache(cache_dir: Path, executed: list[tuple[Path, nbformat.NotebookNode, Timing]]):
    """Put executed notebooks in a jupyter-cache at ``cache_dir``, as myst-nb would."""
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    cache = get_cache(str(cache_dir))
    for path, nb, timing in executed:
        cache.cache_notebook_bundle(
            CacheBundleIn(nb, str(path), data={"execution_seconds": timing.wall}),
            check_validity=False,
            overwrite=True,
        )
        cache.match_cache_notebook(read_page(path))  # KeyError if a build would not match


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("pages", nargs="*", type=Path, help="default: every page of the book")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="pages at a time")
    parser.add_argument("--cache", type=Path, help="store the executed pages in this cache")
    parser.add_argument("--cells", type=int, default=0, help="print each page's N slowest cells")
    parser.add_argument("--json", type=Path, help="write the timings to this file")
    parser.add_argument("--save", type=Path, help="write the executed notebooks to this folder")
    args = parser.parse_args(argv)

    pages = [path.resolve() for path in args.pages] or book_pages()
    started = time.perf_counter()
    executed = execute_pages(pages, args.jobs, args.cells)
    wall = time.perf_counter() - started
    timings = [timing for _, _, timing in executed]
    cpu = sum(timing.cpu for timing in timings)
    print(f"{len(timings)} pages in {wall:.1f} s wall, {cpu:.1f} s CPU, {args.jobs} at a time")
    if args.json:
        args.json.write_text(json.dumps([asdict(t) for t in timings], indent=1) + "\n")
    failed = [timing for timing in timings if timing.error]
    for timing in failed:
        print(f"{timing.page}: execution failed\n{timing.error}", file=sys.stderr)
    if failed:
        return 1
    if args.save:
        args.save.mkdir(parents=True, exist_ok=True)
        for path, nb, _ in executed:
            nbformat.write(nb, args.save / f"{path.stem}.ipynb")
    if args.cache:
        store_in_cache(args.cache, executed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
