"""Build the book's HTML as ``jupyter-book build`` does, with Sphinx reading in parallel.

``jupyter-book build . --builder html -W -n --keep-going`` reads (and so executes) the
chapters one after another, which leaves one of this machine's two cores idle for most
of the build. Its command line has no option for Sphinx's parallel read, but the
function it calls, :func:`jupyter_book.sphinx.build_sphinx`, takes ``jobs``: this script
calls it with the same configuration the command line would make (``_config.yml``,
``_toc.yml``, nitpicky, warnings as errors, keep going) and ``jobs`` set to the number of
cores. Every chapter is still executed in its own fresh kernel; only two run at a time.
Cross-document glue (``{glue:text}`` with a ``path::key``) is resolved after all pages
are read, so the order in which the processes read the pages does not matter.

Usage, from the repository root (``make book`` calls it)::

    .venv/bin/python tools/build_book.py            # as many jobs as cores
    .venv/bin/python tools/build_book.py --jobs 1   # serial, as jupyter-book build
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

from jupyter_book.sphinx import build_sphinx

ROOT = Path(__file__).resolve().parent.parent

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


def build(jobs: int) -> int:
    """Build ``_build/html`` with ``jobs`` parallel readers; return Sphinx's exit code."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    for module_name in UNDECLARED_PARALLEL_SAFE:
        _declare_parallel_safe(module_name)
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
        },
        builder="html",
        warningiserror=True,
        keep_going=True,
        jobs=jobs,
    )
    if isinstance(result, Exception):
        raise result
    return int(result)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="parallel readers (cores)"
    )
    args = parser.parse_args(argv)
    return build(args.jobs)


if __name__ == "__main__":
    sys.exit(main())
