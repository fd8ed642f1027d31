"""Numbers as the prose shows them: fixed notation where it reads, powers of ten elsewhere.

A glued number in the text reads as a number, never as ``1e-15`` or ``-1.4e-02``:
:func:`readable` gives ``0.014``, ``−0.014`` or ``4 × 10⁻¹⁵``, with a true minus sign and
superscript exponents, for ``glue(name, readable(value), display=False)``.
"""

from __future__ import annotations

import math

from agv._checks import count, real

__all__ = ["readable"]

_SUPERSCRIPTS = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
#: Magnitudes written in fixed notation: from one thousandth to below a hundred thousand.
FIXED_RANGE = (1e-3, 1e5)


def readable(value: float, significant: int = 2) -> str:
    """``value`` rounded to ``significant`` digits, in fixed notation inside
    :data:`FIXED_RANGE` and as ``m × 10ⁿ`` outside it.

    Parameters
    ----------
    value : float
        A finite number.
    significant : int
        Significant digits kept (at least 1).

    Returns
    -------
    str
        For example ``"0.014"``, ``"−3.2"``, ``"2 × 10⁻¹⁵"``, ``"1.5 × 10⁶"``, ``"0"``.
    """
    value = real(value, "value")
    significant = count(significant, "significant")
    if value == 0.0:
        return "0"
    sign = "−" if value < 0 else ""
    magnitude = abs(value)
    exponent = math.floor(math.log10(float(f"{magnitude:.{significant - 1}e}")))
    if FIXED_RANGE[0] <= magnitude < FIXED_RANGE[1]:
        decimals = significant - 1 - exponent
        if decimals < 0:  # round the integer part, 12345 to 12000
            return sign + f"{round(magnitude, decimals):.0f}"
        return sign + f"{magnitude:.{decimals}f}"
    mantissa = f"{magnitude / 10**exponent:.{significant - 1}f}"
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    power = f"10{str(exponent).translate(_SUPERSCRIPTS)}"
    return sign + (power if mantissa == "1" else f"{mantissa} × {power}")
