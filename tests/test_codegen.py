"""Generated straight-line code: the same numbers as sympy, from both printers."""

import numpy as np
import pytest
import sympy as sp

from agv import codegen

x, y, s = sp.symbols("x y s")
EXPRESSIONS = [sp.sin(x) * y + sp.sqrt(x**2 + y**2), 1 / (1 + x**2), sp.Integer(3), sp.Integer(0)]


def reference(xv, yv):
    return [np.sin(xv) * yv + np.hypot(xv, yv), 1 / (1 + xv**2), 3.0, 0.0]


def test_math_code_returns_one_float_per_expression():
    function = codegen.generate([x, y], EXPRESSIONS, "math")
    np.testing.assert_allclose(function(0.3, -2.0), reference(0.3, -2.0), rtol=1e-15)


def test_numpy_code_writes_one_row_per_expression_constants_included():
    function = codegen.generate([x, y], EXPRESSIONS, "numpy")
    xs, ys = np.array([0.1, 0.2, 0.3]), np.array([1.0, -1.0, 2.0])
    out = function(xs, ys)
    assert out.shape == (4, 3)
    for row, expected in zip(out, reference(xs, ys), strict=True):
        np.testing.assert_allclose(row, np.broadcast_to(expected, xs.shape), rtol=1e-15)


def test_steps_are_computed_in_order_and_used_by_the_outputs():
    # s = x + y, then outputs in s: (x + y)^2 and sin(x + y).
    function = codegen.generate([x, y], [s**2, sp.sin(s)], "math", steps=[([s], [x + y])])
    np.testing.assert_allclose(function(0.5, 0.25), [0.75**2, np.sin(0.75)], rtol=1e-15)


def test_numbers_round_trip_a_double():
    value = 0.1 + 0.2  # not a short decimal
    (expression,) = codegen.substitute_numbers([x * y], {y: value})
    assert codegen.generate([x], [expression], "math")(1.0)[0] == value


def test_undefined_symbols_and_unknown_modules_are_refused():
    with pytest.raises(ValueError, match="not defined"):
        codegen.generate([x], [x * y], "math")
    with pytest.raises(ValueError, match="module"):
        codegen.generate([x], [x], "fortran")


def test_the_disk_cache_keeps_the_printed_code_and_skips_the_build(tmp_path, monkeypatch):
    monkeypatch.setenv("AGV_CODE_CACHE", str(tmp_path))
    builds = []

    def build():
        builds.append(1)
        return codegen.source([x, y], EXPRESSIONS, "math", "cached_function")

    first = codegen.cached("test-key", "math", "cached_function", build)
    second = codegen.cached("test-key", "math", "cached_function", build)
    assert len(builds) == 1 and len(list(tmp_path.iterdir())) == 1
    assert first(0.3, -2.0) == second(0.3, -2.0)
    np.testing.assert_allclose(second(0.3, -2.0), reference(0.3, -2.0), rtol=1e-15)
    codegen.cached("another-key", "math", "cached_function", build)
    assert len(builds) == 2


def test_an_empty_cache_setting_turns_the_cache_off(tmp_path, monkeypatch):
    monkeypatch.setenv("AGV_CODE_CACHE", "")
    assert codegen.cache_directory() is None
    builds = []

    def build():
        builds.append(1)
        return codegen.source([x], [x**2], "numpy", "squares")

    for _ in range(2):
        np.testing.assert_allclose(
            codegen.cached("k", "numpy", "squares", build)(np.array([3.0]))[0], [9.0]
        )
    assert len(builds) == 2
