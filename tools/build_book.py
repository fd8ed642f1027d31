"""Build the book's HTML as ``jupyter-book build`` does, with both cores kept busy.

``jupyter-book build . --builder html -W -n --keep-going`` reads (and so executes) the
chapters one after another, which leaves one of this machine's two cores idle for most
of the build; Sphinx's parallel read would use both, but it hands each process a fixed
chunk of pages in name order, and one process ends up with most of the long chapters.
So the build is done in two steps:

1. Every page that runs code is executed first, in a pool of one process per core that
   takes the pages longest first (``tools/execute_pages.py``), each page in its own fresh
   kernel with its own folder as working directory, exactly as myst-nb would execute it.
   The executed notebooks go into a new jupyter-cache under ``_build``.
2. Sphinx then reads every page from scratch (a fresh environment) in myst-nb's cache
   mode, pointed at that cache: it renders the outputs just computed instead of
   executing the pages a second time. The build fails if Sphinx had to execute a page
   itself (its notebook did not match the one executed in step 1), so every page is
   executed once per build and only once.

The build uses jupyter-book's own :func:`jupyter_book.sphinx.build_sphinx` with the
configuration its command line would make (``_config.yml``, ``_toc.yml``, nitpicky,
warnings as errors, keep going), and Sphinx reads with ``jobs`` processes.
Cross-document glue (``{glue:text}`` with a ``path::key``) is resolved after all pages
are read, so the order in which pages are executed or read does not matter.
``_config.yml`` itself still says ``execute_notebooks: force``, so that a plain
``jupyter-book build`` executes every page as before.

Usage, from the repository root (``make book`` calls it)::

    .venv/bin/python tools/build_book.py            # as many jobs as cores
    .venv/bin/python tools/build_book.py --jobs 1   # one page at a time, one reader
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import sys
import time
from pathlib import Path

import execute_pages  # tools/execute_pages.py, beside this script
from jupyter_book.sphinx import build_sphinx

ROOT = Path(__file__).resolve().parent.parent
#: The jupyter-cache that holds this build's executed pages (a new one for every build).
CACHE = ROOT / "_build" / ".jupyter_cache"

#: Extensions of the book that are safe in parallel but do not say so (their ``setup``
#: returns no metadata, so Sphinx would fall back to a serial read), with the reason.
UNDECLARED_PARALLEL_SAFE = {
    # A dependency of jupyter-book that numbers chapters across the book's parts: it only
    # replaces TocTreeCollector.assign_section_numbers, which Sphinx calls in the main
    # process after the readers' environments are merged, and keeps no state per page.
    "sphinx_multitoc_numbering": "numbers sections after the merge",
    # Copies MathJax into the output when the build has finished (main process) and sets
    # mathjax_path at set-up; it never sees a page.
    "sphinx-mathjax-offline": "acts at set-up and after the build only",
    # jupyter-book's LaTeX support: its transforms act only when the builder is LaTeX
    # (it declares parallel writing safe, reading undeclared).
    "sphinx_jupyterbook_latex": "transforms only LaTeX builds",
}


def _declare_parallel_safe(module_name: str) -> None:
    """Make ``module_name``'s Sphinx ``setup`` return the parallel-safety metadata."""
    module = importlib.import_module(module_name)
    original = module.setup

    def setup(app):
        metadata = original(app) or {}
        return {**metadata, "parallel_read_safe": True, "parallel_write_safe": True}

    module.setup = setup


def execute(jobs: int) -> bool:
    """Execute every page of the book into a new :data:`CACHE`; False if one failed."""
    shutil.rmtree(CACHE, ignore_errors=True)
    started = time.perf_counter()
    executed = execute_pages.execute_pages(execute_pages.book_pages(), jobs)
    failed = [timing for _, _, timing in executed if timing.error]
    for timing in failed:
        print(f"{timing.page}: execution failed\n{timing.error}", file=sys.stderr)
    cpu = sum(timing.cpu for _, _, timing in executed)
    print(
        f"executed {len(executed)} pages in {time.perf_counter() - started:.1f} s "
        f"({cpu:.1f} s CPU, {jobs} at a time)"
    )
    if failed:
        return False
    execute_pages.store_in_cache(CACHE, executed)
    return True


def executed_by_sphinx(since: float) -> list[str]:
    """The pages that Sphinx executed itself: cache records made after ``since``."""
    from jupyter_cache import get_cache

    records = get_cache(str(CACHE)).list_cache_records()
    return [record.uri for record in records if record.created.timestamp() >= since]


def build(jobs: int) -> int:
    """Execute the pages, then build ``_build/html`` with ``jobs`` parallel readers;
    return Sphinx's exit code (1 if a page failed or Sphinx executed one itself)."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if not execute(jobs):
        return 1
    for module_name in UNDECLARED_PARALLEL_SAFE:
        _declare_parallel_safe(module_name)
    started = time.time()
    result = build_sphinx(
        ROOT,
        ROOT / "_build" / "html",
        use_external_toc=True,
        noconfig=True,
        path_config=ROOT / "_config.yml",
        confoverrides={
            "external_toc_path": (ROOT / "_toc.yml").as_posix(),
            "latex_individualpages": False,
            "nitpicky": True,
            "nb_execution_mode": "cache",
            "nb_execution_cache_path": CACHE.as_posix(),
        },
        builder="html",
        freshenv=True,
        warningiserror=True,
        keep_going=True,
        jobs=jobs,
    )
    if isinstance(result, Exception):
        raise result
    again = executed_by_sphinx(started)
    if again:
        print(
            "Sphinx executed these pages itself (their notebooks did not match the ones "
            f"executed first): {', '.join(again)}",
            file=sys.stderr,
        )
        return 1
    return int(result)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="pages at a time, readers"
    )
    args = parser.parse_args(argv)
    return build(args.jobs)


if __name__ == "__main__":
    sys.exit(main())
