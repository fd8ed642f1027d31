"""Execute chapter notebooks and store them in the form kept in git.

The notebooks under ``notebooks/`` are stored with their outputs stripped, except the
cells marked for nbval with a ``# NBVAL_CHECK_OUTPUT`` comment line (or the cell tag
``nbval-check-output``): those keep the outputs that ``pytest --nbval-lax`` compares
against a fresh run. Execution counts, timing metadata and version numbers are removed
too, so that a change to a chapter shows up as a small diff.

Usage::

    python tools/refresh_outputs.py notebooks/*.ipynb          # execute, store stripped
    python tools/refresh_outputs.py --strip-only NB.ipynb      # strip, do not execute
    python tools/refresh_outputs.py --check notebooks/*.ipynb  # fail if not stored stripped
    python tools/refresh_outputs.py --full-to _build/executed NB.ipynb
                                            # execute, keep every output, write a copy

Each notebook is executed in a fresh kernel with its own folder as working directory,
as Jupyter Book and nbval do.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

MARKER = "NBVAL_CHECK_OUTPUT"
MARKER_TAG = "nbval-check-output"
# nbval ignores these when comparing outputs; storing them would only bloat the diffs.
DROPPED_MIME = ("image/png", "image/jpeg")
# Cell metadata that Jupyter front ends and nbclient add and nobody needs in git.
NOISY_CELL_METADATA = (
    "execution",
    "collapsed",
    "scrolled",
    "ExecuteTime",
    "jp-MarkdownHeadingCollapsed",
)
# Notebook metadata kept; anything else (widgets state, front-end settings) is dropped.
KEPT_NOTEBOOK_METADATA = ("kernelspec", "language_info", "jupytext", "mystnb", "myst")
KEPT_LANGUAGE_INFO = ("codemirror_mode", "file_extension", "mimetype", "name", "pygments_lexer")
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}


def is_checked(cell: nbformat.NotebookNode) -> bool:
    """Whether nbval compares this cell's outputs (same rule as nbval's own)."""
    if MARKER_TAG in cell.get("metadata", {}).get("tags", []):
        return True
    for line in cell.source.splitlines():
        line = line.strip()
        if line.startswith("#") and line.lstrip("#").strip() == MARKER:
            return True
    return False


def clean_output(output: nbformat.NotebookNode, count: int) -> nbformat.NotebookNode:
    """An output as stored: images dropped, execution count renumbered."""
    output = copy.deepcopy(output)
    if "data" in output:
        for mime in DROPPED_MIME:
            output["data"].pop(mime, None)
        for mime in DROPPED_MIME:
            output.get("metadata", {}).pop(mime, None)
    if output.get("output_type") == "execute_result":
        output["execution_count"] = count
    return output


def strip(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Return the notebook in its stored form (the input is not modified)."""
    nb = copy.deepcopy(nb)
    checked = 0
    for cell in nb.cells:
        for key in NOISY_CELL_METADATA:
            cell.get("metadata", {}).pop(key, None)
        if cell.cell_type != "code":
            cell.pop("outputs", None)
            cell.pop("execution_count", None)
            continue
        if is_checked(cell):
            # nbval refuses a cell with outputs and no execution count ("unrun reference
            # cell"), so checked cells are numbered 1, 2, ... in order: stable diffs.
            checked += 1
            cell.execution_count = checked
            cell.outputs = [clean_output(out, checked) for out in cell.outputs]
            cell.outputs = [out for out in cell.outputs if out.get("data", True)]
        else:
            cell.execution_count = None
            cell.outputs = []
    meta = {key: nb.metadata[key] for key in KEPT_NOTEBOOK_METADATA if key in nb.metadata}
    meta["kernelspec"] = dict(KERNELSPEC)
    info = meta.get("language_info", {"name": "python"})
    meta["language_info"] = {key: info[key] for key in KEPT_LANGUAGE_INFO if key in info}
    nb.metadata = nbformat.from_dict(meta)
    return nb


def problems(nb: nbformat.NotebookNode) -> list[str]:
    """What keeps a notebook from being in its stored form, as readable messages."""
    found = []
    for index, cell in enumerate(nb.cells):
        where = f"cell {index}"
        if cell.cell_type != "code":
            continue
        for output in cell.get("outputs", []):
            if "image/svg+xml" in output.get("data", {}):
                found.append(f"{where}: SVG output (figures must be PNG)")
        if cell.get("execution_count") is not None and not is_checked(cell):
            found.append(f"{where}: execution count {cell.execution_count} stored")
        if cell.get("outputs") and not is_checked(cell):
            found.append(f"{where}: outputs stored in a cell not marked {MARKER}")
    if not found and nbformat.writes(strip(nb)) != nbformat.writes(nb):
        found.append("metadata or outputs differ from the stored form")
    return found


def execute(nb: nbformat.NotebookNode, path: Path, timeout: int) -> nbformat.NotebookNode:
    """Run every cell in a fresh kernel, in the notebook's folder; raise on the first error."""
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent.resolve())}},
        record_timing=False,
    )
    client.execute()
    return nb


def write(nb: nbformat.NotebookNode, path: Path) -> None:
    nbformat.validate(nb)
    text = nbformat.writes(nb)
    if not text.endswith("\n"):
        text += "\n"
    path.write_text(text, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="+", type=Path)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--strip-only", action="store_true", help="strip without executing")
    mode.add_argument(
        "--check", action="store_true", help="only report notebooks not stored stripped"
    )
    mode.add_argument(
        "--full-to", type=Path, metavar="DIR", help="write fully executed copies to DIR"
    )
    parser.add_argument("--timeout", type=int, default=600, help="seconds per cell (default 600)")
    args = parser.parse_args(argv)

    failed = 0
    for path in args.notebooks:
        nb = nbformat.read(path, as_version=4)
        if args.check:
            found = problems(nb)
            for message in found:
                print(f"{path}: {message}")
            failed += bool(found)
            continue
        if not args.strip_only:
            start = time.perf_counter()
            try:
                execute(nb, path, args.timeout)
            except CellExecutionError as error:
                print(f"{path}: execution failed\n{error}", file=sys.stderr)
                failed += 1
                continue
            print(f"{path}: executed in {time.perf_counter() - start:.1f} s")
        if args.full_to:
            args.full_to.mkdir(parents=True, exist_ok=True)
            target = args.full_to / path.name
            write(nb, target)
            print(f"{path}: written with all outputs to {target}")
        else:
            write(strip(nb), path)
    if args.check and failed:
        print(
            f"{failed} notebook(s) not in stored form; run: make outputs "
            "(or python tools/refresh_outputs.py --strip-only NOTEBOOK)"
        )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
