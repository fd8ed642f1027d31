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

import math
from collections.abc import Callable, Mapping, Sequence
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
        namespace = {k: getattr(math, k) for k in dir(math) if not k.startswith("_")}
        entries = ", ".join(printer.doprint(expression) for expression in reduced)
        source = [header, *body, *lines, f"    return ({entries},)"]
    else:
        namespace = {"zeros": np.zeros, **{k: getattr(np, k) for k in _NUMPY_FUNCTIONS}}
        constant = [(i, float(e)) for i, e in enumerate(reduced) if not e.free_symbols and e != 0]
        variable = [(i, e) for i, e in enumerate(reduced) if e.free_symbols]
        source = [
            header,
            f"    out = zeros(({len(reduced)}, len({names.arguments[0]})))",
            *(f"    out[{i}] = {value!r}" for i, value in constant),
            *body,
            *lines,
            *(f"    out[{i}] = {printer.doprint(e)}" for i, e in variable),
            "    return out",
        ]
    exec("\n".join(source), namespace)  # the code printed from sympy just above
    return namespace[name]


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
