"""Numbers for people: the digits an uncertainty allows, as LaTeX maths or plain text.

A value with a standard error is written in the concise notation of metrology,
``0.9481(9)``: the digits in parentheses are the standard error in units of the
last digit shown. The standard error keeps two significant digits when its
leading digit is 1 or 2 and one otherwise (the Particle Data Group's rule,
simplified), and the value is rounded to the same decimal place; a value never
shows more than :data:`MAX_DIGITS` significant digits: where the standard error
is below the last of those, the value stands alone (``27.31``: every digit shown
is certain), which captions say as "no parentheses: exact to the digits shown". Small and large
magnitudes use a power of ten, ``1.23(4) x 10^-5``. Without a standard error a
number gets three significant digits.
"""

from __future__ import annotations

import math

__all__ = ["MAX_DIGITS", "number", "value_se", "latex_escape", "interval"]

MAX_DIGITS = 4

_LATEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "_": r"\_", "#": r"\#", "$": r"\$", "{": r"\{",
          "}": r"\}", "^": r"\^{}", "~": r"\textasciitilde{}", "<": "$<$", ">": "$>$", "|": "$|$"}


def latex_escape(s: str) -> str:
    """Escape LaTeX's special characters in plain text."""
    return "".join(_LATEX.get(ch, ch) for ch in str(s))


def _exp10(x: float) -> int:
    return int(math.floor(math.log10(abs(x))))


def _sci(mantissa: str, e: int, latex: bool) -> str:
    if e == 0:
        return mantissa
    return f"{mantissa}\\times10^{{{e}}}" if latex else f"{mantissa}e{e:+d}"


def _wrap(s: str, latex: bool) -> str:
    return f"${s}$" if latex else s


def number(x, digits: int = 3, latex: bool = True) -> str:
    """``x`` with ``digits`` significant digits (integers as they are); ``--`` if not finite."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "--"
    if isinstance(x, int) or (hasattr(x, "dtype") and x.dtype.kind in "iu"):  # counts are shown whole
        return _wrap(str(int(x)), latex)
    x = float(x)
    if x == 0:
        return _wrap("0", latex)
    e = _exp10(x)
    if -3 <= e < 4:
        decimals = max(0, digits - 1 - e)
        s = f"{round(x, decimals):.{decimals}f}"
        if _exp10(float(s)) > e and decimals > 0:  # rounding carried into a new digit (9.996 -> 10.00)
            s = f"{float(s):.{decimals - 1}f}"
        return _wrap(s, latex)
    m = f"{x / 10**e:.{digits - 1}f}"
    if abs(float(m)) >= 10:
        e += 1
        m = f"{x / 10**e:.{digits - 1}f}"
    return _wrap(_sci(m, e, latex), latex)


def value_se(v, se, latex: bool = True) -> str:
    """``v`` with its standard error ``se`` in concise notation (see the module docstring)."""
    if v is None or not math.isfinite(float(v)):
        return "--"
    v = float(v)
    if se is None or not math.isfinite(float(se)) or float(se) <= 0:
        return number(v, 3, latex)
    se = float(se)
    e_se = _exp10(se)
    lead = int(se / 10**e_se)
    d = e_se - 1 if lead < 3 else e_se  # decimal exponent of the last digit shown
    units = round(se / 10.0**d)
    if units >= (100 if lead < 3 else 10):  # 0.0999 -> 0.10: one more digit place
        d += 1
        units = round(se / 10.0**d)
    e_v = _exp10(v) if v != 0 else d
    if e_v - d + 1 > MAX_DIGITS:  # the s.e. is below the last digit a value may show: the digits shown are exact
        return number(v, MAX_DIGITS, latex)
    E = max(e_v, d)
    if -3 <= E < 4 and d <= 0:
        decimals = -d
        return _wrap(f"{round(v, decimals):.{decimals}f}({units})", latex)
    if 0 < d and E < 6:  # large numbers: the s.e. in the value's units
        pm = "\\pm" if latex else "+-"
        return _wrap(f"{round(v, -d):.0f} {pm} {units * 10**d:.0f}", latex)
    decimals = max(E - d, 0)
    return _wrap(_sci(f"{v / 10.0**E:.{decimals}f}({units})", E, latex), latex)


def interval(v, lo, hi, digits: int = 3, latex: bool = True) -> str:
    """``v [lo, hi]`` with ``digits`` significant digits each."""
    parts = [number(x, digits, latex) for x in (v, lo, hi)]
    if latex:
        parts = [p[1:-1] if p.startswith("$") else p for p in parts]
        return f"${parts[0]}$ [${parts[1]}$, ${parts[2]}$]"
    return f"{parts[0]} [{parts[1]}, {parts[2]}]"
