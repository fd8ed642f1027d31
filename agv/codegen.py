"""Straight-line Python functions generated from sympy expressions.

:func:`sympy.lambdify` makes one function per expression list, with its inputs as
arguments. The filters call the model hundreds of thousands of times on tiny arrays, where
the cost is the number of numpy calls, not the arithmetic; this module generates leaner
code from the same expressions:

* the vehicle's parameters are substituted as numbers before the common subexpressions are
  eliminated (:func:`sympy.cse`), so that the generated code does no work that depends on
  the parameters alone;
* ``module="math"`` gives a function of Python floats that returns a tuple of floats, for
  a single state, where a ``math.sin`` costs a tenth of a ``numpy.sin``;
* ``module="numpy"`` gives a function of 1-D arrays that writes the entries into the rows
  of one new output array, so that the many zeros of a Jacobian cost nothing and no
  entry is broadcast or stacked afterwards.

Both are generated from the same expressions and agree to rounding.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Literal

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

Module = Literal["math", "numpy"]
#: Digits of the numbers substituted for parameters: enough to round-trip a double.
_DIGITS = 17
#: The numpy functions the printed code may call, by the names NumPyPrinter prints.
_NUMPY_FUNCTIONS = (
    "sin",
    "cos",
    "tan",
    "arcsin",
    "arccos",
    "arctan",
    "arctan2",
    "sqrt",
    "exp",
    "log",
)


def substitute_numbers(
    expressions: Sequence[sp.Expr], values: Mapping[sp.Symbol, float]
) -> list[sp.Expr]:
    """The expressions with each symbol in ``values`` replaced by its number."""
    numbers = {symbol: sp.Float(float(value), _DIGITS) for symbol, value in values.items()}
    return [sp.sympify(expression).xreplace(numbers) for expression in expressions]


def generate(
    arguments: Sequence[sp.Symbol],
    expressions: Sequence[sp.Expr],
    module: Module,
    name: str = "generated",
    *,
    steps: Sequence[tuple[Sequence[sp.Symbol], Sequence[sp.Expr]]] = (),
) -> Callable:
    """Compile ``expressions`` of ``arguments`` into one straight-line function.

    :func:`source` writes the code and :func:`compile_source` turns it into the
    function; this does both.

    Parameters
    ----------
    arguments : sequence of sympy.Symbol
        The inputs, in call order.
    expressions : sequence of sympy.Expr
        The outputs, in the arguments and the targets of ``steps``.
    module : {"math", "numpy"}
        ``"math"``: ``function(*floats) -> tuple`` of ``len(expressions)`` floats.
        ``"numpy"``: ``function(*arrays) -> out``, where the arrays are 1-D of one length
        ``N`` (the first one an array; the others may be floats) and ``out`` is a new
        array of shape ``(len(expressions), N)``, one row per expression.
    name : str
        Name of the generated function, for tracebacks.
    steps : sequence of (targets, values)
        Intermediate results computed in order before the outputs, each a block of
        assignments ``targets[i] = values[i]`` in the symbols known so far (the arguments
        and earlier targets). A composite computation, such as the four stages of a
        Runge-Kutta step, is written as one block per stage, so that each stage's
        expressions are generated once and never substituted into the next.

    Returns
    -------
    callable

    Raises
    ------
    ValueError
        If ``module`` is unknown or an expression uses a symbol not yet defined.
    """
    return compile_source(source(arguments, expressions, module, name, steps=steps), module, name)


def source(
    arguments: Sequence[sp.Symbol],
    expressions: Sequence[sp.Expr],
    module: Module,
    name: str = "generated",
    *,
    steps: Sequence[tuple[Sequence[sp.Symbol], Sequence[sp.Expr]]] = (),
) -> str:
    """The Python source of :func:`generate`'s function (same parameters)."""
    if module not in ("math", "numpy"):
        raise ValueError(f"module must be 'math' or 'numpy', got {module!r}")
    printer = (PythonCodePrinter if module == "math" else NumPyPrinter)(
        {"fully_qualified_modules": False, "standard": "python3"}
    )
    names = _Names(arguments)
    body = []
    for targets, values in steps:
        body += _block(names, targets, values, printer)
    reduced, lines = _reduce(names, expressions, printer)
    header = f"def {name}({', '.join(names.arguments)}):"
    if module == "math":
        entries = ", ".join(printer.doprint(expression) for expression in reduced)
        return "\n".join([header, *body, *lines, f"    return ({entries},)"])
    constant = [(i, float(e)) for i, e in enumerate(reduced) if not e.free_symbols and e != 0]
    variable = [(i, e) for i, e in enumerate(reduced) if e.free_symbols]
    return "\n".join(
        [
            header,
            f"    out = zeros(({len(reduced)}, len({names.arguments[0]})))",
            *(f"    out[{i}] = {value!r}" for i, value in constant),
            *body,
            *lines,
            *(f"    out[{i}] = {printer.doprint(e)}" for i, e in variable),
            "    return out",
        ]
    )


def compile_source(code: str, module: Module, name: str) -> Callable:
    """The function ``name`` defined by ``code`` (from :func:`source`), with ``module``'s
    functions (``math`` or ``numpy``) in its namespace."""
    if module == "math":
        namespace = {k: getattr(math, k) for k in dir(math) if not k.startswith("_")}
    else:
        namespace = {"zeros": np.zeros, **{k: getattr(np, k) for k in _NUMPY_FUNCTIONS}}
    exec(code, namespace)  # code printed from sympy expressions by source()
    return namespace[name]


def cache_directory() -> Path | None:
    """Where generated code is kept between processes: ``$AGV_CODE_CACHE`` if set (an
    empty value turns the cache off), else ``$XDG_CACHE_HOME/agv`` or ``~/.cache/agv``."""
    chosen = os.environ.get("AGV_CODE_CACHE")
    if chosen is not None:
        return Path(chosen) if chosen else None
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "agv"


@functools.cache
def _package_fingerprint() -> str:
    """A hash of the package's source: the cache's entries are valid for this code only."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cached(key: str, module: Module, name: str, build: Callable[[], str]) -> Callable:
    """The function of ``build()``'s source, kept on disk under ``key``.

    Deriving and simplifying the model in sympy takes seconds in every new process (each
    notebook's kernel, each test run); the code it prints does not change unless the
    package's source does. The entry's name holds ``key`` and a hash of the package's
    source, so an edit to the package makes new entries; a failure to write the cache only
    costs the time. The code on disk is exactly what ``build()`` printed.
    """
    directory = cache_directory()
    if directory is None:
        return compile_source(build(), module, name)
    label = hashlib.sha256(f"{key}|{module}|{name}".encode()).hexdigest()[:20]
    path = directory / f"{_package_fingerprint()}-{label}.py"
    try:
        return compile_source(path.read_text(), module, name)
    except OSError:
        pass
    code = build()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_text(code)
        temporary.replace(path)
    except OSError:
        pass
    return compile_source(code, module, name)


class _Names:
    """Plain names for the symbols of a program: ``_a0, ...`` for the arguments, ``_vN``
    for the targets of its steps, ``_tN`` for common subexpressions."""

    def __init__(self, arguments: Sequence[sp.Symbol]) -> None:
        self.known: dict[sp.Symbol, sp.Symbol] = {}
        self.arguments = [str(self.define(symbol, "_a")) for symbol in arguments]
        self.temporaries = sp.numbered_symbols("_t")

    def define(self, symbol: sp.Symbol, prefix: str = "_v") -> sp.Symbol:
        plain = sp.Symbol(f"{prefix}{len(self.known)}")
        self.known[symbol] = plain
        return plain

    def rename(self, expressions: Sequence[sp.Expr]) -> list[sp.Expr]:
        renamed = [sp.sympify(expression).xreplace(self.known) for expression in expressions]
        unknown = set().union(*(e.free_symbols for e in renamed)) - set(self.known.values())
        if unknown:
            raise ValueError(f"expressions use symbols that are not defined yet: {unknown}")
        return renamed


def _reduce(
    names: _Names, expressions: Sequence[sp.Expr], printer: PythonCodePrinter
) -> tuple[list[sp.Expr], list[str]]:
    """Common subexpressions of ``expressions``: the reduced expressions and the lines."""
    replacements, reduced = sp.cse(names.rename(expressions), symbols=names.temporaries)
    return reduced, [f"    {symbol} = {printer.doprint(value)}" for symbol, value in replacements]


def _block(
    names: _Names,
    targets: Sequence[sp.Symbol],
    values: Sequence[sp.Expr],
    printer: PythonCodePrinter,
) -> list[str]:
    """The lines of one step: its common subexpressions, then ``target = value``."""
    reduced, lines = _reduce(names, values, printer)
    plain = [names.define(target) for target in targets]
    return [
        *lines,
        *(f"    {t} = {printer.doprint(e)}" for t, e in zip(plain, reduced, strict=True)),
    ]
