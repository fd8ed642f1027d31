"""Time a clean build of the book: what ``make clean && make book`` does, venv excluded.

Removes ``_build``, then runs ``tools/build_book.py`` (what ``make book`` runs:
jupyter-book's build, every notebook executed, warnings as errors, Sphinx reading with
one process per core) with the repository's ``.venv``, and prints the wall-clock
seconds. Run it after ``make venv``::

    .venv/bin/python benchmarks/book_build.py            # one clean build
    .venv/bin/python benchmarks/book_build.py --repeat 3  # best and all of three

The build's own output goes to ``benchmarks/.results/book_build_N.log`` (not kept in
git); a failed build is an error, not a time.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "_build"
COMMAND = ["python", "tools/build_book.py"]


def clean_build(log: Path) -> float:
    """Remove the build folder, build the book once, return the seconds it took."""
    shutil.rmtree(BUILD, ignore_errors=True)
    bin_dir = ROOT / ".venv" / "bin"
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("TQDM_DISABLE", "1")
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    start = time.perf_counter()
    result = subprocess.run(
        [str(bin_dir / COMMAND[0]), *COMMAND[1:]],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        check=False,
    )
    seconds = time.perf_counter() - start
    log.parent.mkdir(parents=True, exist_ok=True)
    log.write_text(result.stdout, encoding="utf-8")
    if result.returncode != 0:
        raise SystemExit(f"book build failed (exit {result.returncode}); see {log}")
    return seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=1, help="number of clean builds")
    args = parser.parse_args(argv)

    times = []
    for run in range(args.repeat):
        seconds = clean_build(ROOT / "benchmarks" / ".results" / f"book_build_{run}.log")
        times.append(seconds)
        print(f"clean book build {run + 1}/{args.repeat}: {seconds:.1f} s", flush=True)
    notebooks = len(list((ROOT / "notebooks").glob("*.ipynb")))
    print(
        f"book_build: best {min(times):.1f} s over {len(times)} run(s); "
        f"{notebooks} notebooks; {os.cpu_count()} cores; Python {platform.python_version()}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
